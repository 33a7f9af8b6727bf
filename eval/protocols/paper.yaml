# The SAIL paper's simulation protocol (Table 1 of the paper; sail eval
# --protocol paper). From its appendix:
# - "Simulation Experiment Details": the policy executes 8 of its predicted
#   actions before the next inference and 4 more while inference is running,
#   which simulates the sensing-inference delay. So the delay is 4 actions
#   (it scales with the speed), and no method pauses for inference: its DP
#   runs at SOD 1.08, faster than its demos, which a pause per inference
#   would rule out. Diffusion Policy and its relatives therefore place each
#   chunk latency-aware here, as SAIL does.
# - "Controller and SAIL parameters for each simulated task": SAIL's OSC
#   stiffness Kp and damping ratio, and "the upper bound of c in adaptive
#   speed modulation", which is SAIL's c_slow (c < 1 is faster; the paper's
#   SOD of 3.20 on Can at c 0.5 needs a c_fast below it). Here it is SAIL's
#   c_fast, with c_slow 1, and DP-Fast's and BID-Fast's fixed c: with our
#   policies SAIL loses episodes at c_slow = the table's c (docs/sail.md,
#   "What the paper's c is"); sail_slow_speed and sail_fast_speed per task
#   run the other reading.
# - "Optimal Hyperparameter for Consistency Guiding": SAIL's CFG weight and
#   its tracking-error bounds (TEB) for error-adaptive guidance.
# The paper's prediction horizon is 32; the shipped policies predict 16
# (policy/checkpoints/README.md), which changes nothing here: the delay of 4
# actions equals their H_c = 4, so guidance lands on the actions executed
# during the delay, as the paper's does.
name: paper
delay_actions: 4
action_steps: 8
latency_aware_baselines: true
tasks_required: true
tasks:
  lift:   {speed: 0.2, sail_gains: "3000:0.5",  guidance_weight: 1, teb_pos_m: 0.02, teb_ori_rad: 0.05}
  can:    {speed: 0.5, sail_gains: "3000:0.5",  guidance_weight: 0, teb_pos_m: 0.02, teb_ori_rad: 0.05}
  square: {speed: 1.0, sail_gains: "1000:1.0",  guidance_weight: 1, teb_pos_m: 0.02, teb_ori_rad: 0.05}
  stack:  {speed: 0.2, sail_gains: "3000:0.75", guidance_weight: 0, teb_pos_m: 0.01, teb_ori_rad: 0.03}
