# The Pack Chicken SAIL policy (in training: see policy/checkpoints/README.md,
# Pack Chicken): SAIL and its ablations.
# Both breasts by their fitted poses (object: the pose of a soft object is
# the rigid fit of its nodes; their place and yaw are seeded, breast_b lies
# across and is turned on the way) and by their offsets from the tool, the
# container fixed; each action's position as an offset from the tool,
# critical head on the AWE + DBSCAN labels of 'sail label'. 40 000 steps at
# batch 64 (about 18 passes over the ~140 000 training windows of 300 demos
# of about 23 s). 1 LibTorch thread: the commanded-pose policy trains beside it
# on the 2 cores.
obs_keys: [robot0_eef_pos, robot0_eef_quat, robot0_gripper_width, object, object_rel_pos]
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
train_steps: 40000
learning_rate: 3.0e-4
warmup_steps: 500
val_every: 2000
checkpoint_every: 2000
threads: 1
