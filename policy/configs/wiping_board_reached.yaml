# The shipped Wiping Board SAIL policy
# (policy/checkpoints/wiping_board_reached): SAIL and its ablations. The
# reached pose of a press is the eraser resting on the board, so a policy of
# reached poses presses with little force (docs/demonstrations.md: replays
# of reached poses wipe 28 % of the lines, of commanded ones 84 %).
# The eraser by its pose (its yaw is seeded and the grasp goes across its
# narrow side) and by its offset from the tool, and the line (marks: its
# ends and the fraction still marked; its place and direction are
# seeded); each action's position as an offset from the tool, critical head
# on the AWE + DBSCAN labels of 'sail label'. 16 000 steps at batch 64
# (about 17 passes over the ~61 000 training windows of 300 demos of about
# 10 s). 1 LibTorch thread: the commanded-pose policy trains beside it on the
# 2 cores.
obs_keys: [robot0_eef_pos, robot0_eef_quat, robot0_gripper_width, object, object_rel_pos, marks]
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
batch_size: 64
train_steps: 16000
learning_rate: 3.0e-4
warmup_steps: 500
val_every: 2000
checkpoint_every: 2000
threads: 1
