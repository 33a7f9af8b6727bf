# ACT on reached poses (sail_act) for Lift, Can, Square and Stack, which observe the
# same keys: policy/checkpoints/<task>_act_reached.
# ACT (Zhao et al. 2023) as its reference code trains it, scaled for a
# 2-core CPU: a CVAE whose 4-layer transformer encoder maps the chunk to the
# style variable z (32-D), a 4-layer encoder over [z, observation] and one
# decoder layer (the reference code's 7 feed only the first layer's output
# to the action head) whose 16 queries give the chunk; L1 loss, KL weight 10,
# dropout 0.1. 128 wide (ACT: 512) with 512-unit feed-forward layers.
# One observation row (ACT's), the observations and relative action
# positions of policy/configs/<task>_reached.yaml, and the critical head on
# the dataset's labels. 20 000 steps at batch 64 (on Lift's 300 demos about 29
# passes); train with --rollout-every 5000 for the success curve.
backbone: act
act: {hidden_dim: 128, heads: 8, encoder_layers: 4, decoder_layers: 1, feedforward_dim: 512, latent_dim: 32, dropout: 0.1, kl_weight: 10}
obs_keys: [robot0_eef_pos, robot0_eef_quat, robot0_gripper_width, object, object_rel_pos]
obs_horizon: 1
pred_horizon: 16
cond_horizon: 0
action_source: reached
action_positions: relative
critical_head: true
critical_labels: dataset
batch_size: 64
train_steps: 20000
learning_rate: 1.0e-4
warmup_steps: 500
val_every: 1000
checkpoint_every: 1000
threads: 1
