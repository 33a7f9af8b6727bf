# An example latency file for a hardware-in-the-loop rehearsal (all delays in
# sim time, drawn per sample from the episode seed; see docs/dds.md).
#   sail server --latency experiments/latency/rehearsal.yaml ...
#   sail rollout --latency experiments/latency/rehearsal.yaml ...   (inference)
# Each value is a SPEC as on the command line: fixed_s, uniform_s | normal_s |
# histogram=<file, relative to this one>, drop, burst=<p>:<n>.
state: "fixed_s=0.004,uniform_s=0.002"     # robot state over the robot's network
command: "fixed_s=0.002,drop=0.001"        # torques back to the robot
gripper: "fixed_s=0.04,uniform_s=0.02"     # a gripper driven over a slower bus
cameras:
  all: "fixed_s=0.03,normal_s=0.005"       # USB cameras: exposure + transfer
  wrist: "fixed_s=0.02,normal_s=0.003"
inference: "fixed_s=0.08,uniform_s=0.04"   # policy inference on the client
