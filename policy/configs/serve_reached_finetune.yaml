# Second stage of policy/checkpoints/bimanual_serve_reached: serve_reached.yaml
# continued from its 15 000-step checkpoint (sail train --init) with a new
# schedule, 20 000 steps from a peak learning rate of 2e-4 (validation
# 0.0083 -> 0.0053, still falling at 15 000 steps).
obs_keys: [robot0_eef_pos, robot0_eef_quat, robot0_gripper_width, robot1_eef_pos, robot1_eef_quat, robot1_gripper_width, object_pos, object_rel_pos]
obs_horizon: 2
pred_horizon: 16
cond_horizon: 4
action_source: reached
action_positions: relative
down_dims: [64, 128, 256]
kernel_size: 5
p_cond: 0.3
critical_head: true
critical_labels: dataset
train_diffusion_steps: 100
inference_steps: 10
batch_size: 64
train_steps: 20000
learning_rate: 2.0e-4
warmup_steps: 200
val_fraction: 0.1
val_every: 1000
checkpoint_every: 2000
seed: 0
threads: 1
