# The Folding Cloth Diffusion Policy baseline (in training: see
# policy/checkpoints/README.md, Folding Cloth), for DP, DP-Fast and SAIL's
# commanded-pose ablation.
# The cloth by its four corners (cloth_corners: x y z of each, from the
# server's ObjectStates_.cloth_points); its place and yaw are seeded and the
# fold brings one side's corners onto the other's. Each action's position
# as an offset from the tool, critical head on the AWE + DBSCAN labels of
# 'sail label'. 20 000 steps at batch 64 (about 18 passes over the ~72 000
# training windows of 300 demos of about 12 s). 1 LibTorch thread: the
# reached-pose policy trains beside it on the 2 cores.
obs_keys: [robot0_eef_pos, robot0_eef_quat, robot0_gripper_width, cloth_corners]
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
train_steps: 20000
learning_rate: 3.0e-4
warmup_steps: 500
val_every: 2000
checkpoint_every: 2000
threads: 1
