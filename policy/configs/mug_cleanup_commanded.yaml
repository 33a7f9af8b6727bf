# The shipped Mug Cleanup Diffusion Policy baseline
# (policy/checkpoints/mug_cleanup_commanded), for DP, DP-Fast and SAIL's
# commanded-pose ablation.
# The Baking recipe on Mug Cleanup: the mug by position (a cup with no
# handle is the same at every yaw) and by its offset from the tool, and the
# drawer's slide (articulation_q: its start is seeded, and the pull, the
# place and the push follow it); each action's position as an offset from
# the tool, critical head on the AWE + DBSCAN labels of 'sail label'.
# 40 000 steps at batch 64 (about 13 passes over the training windows of
# 300 demos). 1 LibTorch thread: the reached-pose policy trains beside it
# on the 2 cores.
obs_keys: [robot0_eef_pos, robot0_eef_quat, robot0_gripper_width, object_pos, object_rel_pos, articulation_q]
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
train_steps: 40000
learning_rate: 3.0e-4
warmup_steps: 500
val_every: 2000
checkpoint_every: 2000
threads: 1
