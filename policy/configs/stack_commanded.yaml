# The shipped Stack Diffusion Policy baseline (policy/checkpoints/stack_commanded):
# DP, DP-Fast, BID-Fast and SAIL's commanded-pose ablation.
# The Square recipe on Stack: both cubes by pose and by their offsets from the
# tool (object_rel_pos), each action's position as an offset from the tool
# (action_positions: relative), 24 000 steps at batch 64 (about 25 passes over
# the 61 659 training windows of 300 demos), critical head on the AWE + DBSCAN
# labels of 'sail label'.
obs_keys: [robot0_eef_pos, robot0_eef_quat, robot0_gripper_width, object, object_rel_pos]
obs_horizon: 2
pred_horizon: 16
cond_horizon: 4
action_source: commanded
action_positions: relative
down_dims: [64, 128, 256]
kernel_size: 5
p_cond: 0.3
critical_head: true
critical_labels: dataset
batch_size: 64
train_steps: 24000
learning_rate: 3.0e-4
warmup_steps: 500
val_every: 2000
checkpoint_every: 2000
threads: 1
