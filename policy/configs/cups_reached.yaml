# The shipped Stacking Cups SAIL policy (policy/checkpoints/stacking_cups_reached):
# low-dimensional, small UNet, reached-pose actions, critical head trained on
# the AWE + DBSCAN labels written by `sail label` (critical_labels: dataset).
# The cups by position (object_pos: a cup's yaw is meaningless and its
# quaternion leaves the normaliser's range in a grasp) and by their offsets
# from the tool (object_rel_pos); tool positions predicted as offsets from
# the observed tool (action_positions: relative; docs/policy.md).
# 1 LibTorch thread: the commanded-pose policy trained beside it on the 2 cores.
# Trained on 300 demos recorded 1 s past success (policy/checkpoints/README.md).
obs_keys: [robot0_eef_pos, robot0_eef_quat, robot0_gripper_width, object_pos, object_rel_pos]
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
train_steps: 40000
learning_rate: 3.0e-4
warmup_steps: 500
val_fraction: 0.1
val_every: 2000
checkpoint_every: 2000
seed: 0
threads: 1
