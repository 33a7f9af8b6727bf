# The shipped Plate Fruits Diffusion Policy baseline
# (policy/checkpoints/plate_fruits_commanded): DP, DP-Fast, BID-Fast and
# SAIL's commanded-pose ablation.
# The Square recipe on Plate Fruits: the two fruits by position (object_pos: a
# rolling sphere's orientation says nothing) and by their offsets from the
# tool (object_rel_pos), each action's position as an offset from the tool
# (action_positions: relative), 28 000 steps at batch 64 (about 14 passes over
# the 128 640 training windows of 300 demos), critical head on the AWE + DBSCAN
# labels of 'sail label'. 1 LibTorch thread: the reached-pose policy trains
# beside it on the 2 cores.
obs_keys: [robot0_eef_pos, robot0_eef_quat, robot0_gripper_width, object_pos, object_rel_pos]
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
train_steps: 28000
learning_rate: 3.0e-4
warmup_steps: 500
val_every: 2000
checkpoint_every: 2000
threads: 1
