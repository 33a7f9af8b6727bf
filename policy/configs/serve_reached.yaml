# The shipped Bimanual Serve SAIL policy (policy/checkpoints/bimanual_serve_reached),
# first stage: both arms' tool poses and grippers observed (actions: 10 per
# arm), tool positions predicted relative to the observed tool
# (action_positions: relative), the objects observed by position and by their
# offsets from each tool (object_pos, object_rel_pos; the peach is a sphere and
# the bowl is round, and their quaternions turn in a grasp to values no demo
# had). 15 000 steps, then serve_reached_finetune.yaml continues it
# (--init) for 20 000 more: at 15 000 steps neither policy of the pair
# succeeds. 1 LibTorch thread: the commanded-pose policy trains beside it.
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
train_steps: 15000
learning_rate: 3.0e-4
warmup_steps: 300
val_fraction: 0.1
val_every: 1000
checkpoint_every: 2000
seed: 0
threads: 1
