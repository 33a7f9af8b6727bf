# The Aggregated Actions baseline on Bimanual Serve
# (policy/checkpoints/bimanual_serve_aggregated): as cups_aggregated.yaml with
# serve_commanded.yaml's observations, merged commanded displacements per arm.
obs_keys: [robot0_eef_pos, robot0_eef_quat, robot0_gripper_width, robot1_eef_pos, robot1_eef_quat, robot1_gripper_width, object_pos, object_rel_pos]
obs_horizon: 2
pred_horizon: 16
cond_horizon: 4
action_source: aggregated
down_dims: [64, 128, 256]
kernel_size: 5
p_cond: 0.3
critical_head: true
critical_labels: dataset
train_diffusion_steps: 100
inference_steps: 10
batch_size: 64
train_steps: 20000
learning_rate: 3.0e-4
warmup_steps: 300
val_fraction: 0.1
val_every: 1000
checkpoint_every: 2000
seed: 0
threads: 1
