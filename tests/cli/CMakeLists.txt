# End-to-end checks of the `sail` executable.
add_test(NAME cli.help COMMAND sail --help)
set_tests_properties(cli.help PROPERTIES PASS_REGULAR_EXPRESSION "model" LABELS unit)

add_test(NAME cli.model_panda_json
         COMMAND sail model --robot franka_panda --q 0,-0.785,0,-2.356,0,1.571,0.785 --json)
set_tests_properties(cli.model_panda_json PROPERTIES
  PASS_REGULAR_EXPRESSION "\"position_m\": \\[[^]]*0\\.3070[0-9]*,[^]]*0\\.486"
  LABELS unit)

add_test(NAME cli.model_ur5e_json COMMAND sail model --robot ur5e --json)
set_tests_properties(cli.model_ur5e_json PROPERTIES
  PASS_REGULAR_EXPRESSION "\"mass_matrix\"" LABELS unit)

add_test(NAME cli.model_unknown_robot COMMAND sail model --robot kuka)
set_tests_properties(cli.model_unknown_robot PROPERTIES WILL_FAIL TRUE LABELS unit)

add_test(NAME cli.model_unknown_robot_message COMMAND sail model --robot kuka)
set_tests_properties(cli.model_unknown_robot_message PROPERTIES
  PASS_REGULAR_EXPRESSION "unknown robot 'kuka'" LABELS unit)

add_test(NAME cli.model_bad_q COMMAND sail model --robot ur5e --q 1,2,x)
set_tests_properties(cli.model_bad_q PROPERTIES PASS_REGULAR_EXPRESSION "'x' is not a number" LABELS unit)

# The server refuses bad worlds with a message and a non-zero exit.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bad_world.yaml "name: w\nrobots: [{name: r, robot: kuka}]\n")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/malformed_world.yaml "name: [w\n")
add_test(NAME cli.server_unknown_robot
         COMMAND sail server --world ${CMAKE_CURRENT_BINARY_DIR}/bad_world.yaml --duration-s 1)
set_tests_properties(cli.server_unknown_robot PROPERTIES PASS_REGULAR_EXPRESSION "unknown robot 'kuka'" LABELS unit)
add_test(NAME cli.server_unknown_robot_fails
         COMMAND sail server --world ${CMAKE_CURRENT_BINARY_DIR}/bad_world.yaml --duration-s 1)
set_tests_properties(cli.server_unknown_robot_fails PROPERTIES WILL_FAIL TRUE LABELS unit)
add_test(NAME cli.server_malformed_world
         COMMAND sail server --world ${CMAKE_CURRENT_BINARY_DIR}/malformed_world.yaml --duration-s 1)
set_tests_properties(cli.server_malformed_world PROPERTIES PASS_REGULAR_EXPRESSION "is not valid YAML: line" LABELS unit)
add_test(NAME cli.server_unknown_world COMMAND sail server --world moon_base --duration-s 1)
set_tests_properties(cli.server_unknown_world PROPERTIES PASS_REGULAR_EXPRESSION "unknown world 'moon_base'" LABELS unit)
add_test(NAME cli.server_bad_render_threads
         COMMAND sail server --render --render-threads many --duration-s 1)
set_tests_properties(cli.server_bad_render_threads PROPERTIES PASS_REGULAR_EXPRESSION
  "--render-threads must be 'auto', 'mesa' or a thread count 0..64, got 'many'" LABELS unit)
add_test(NAME cli.server_bad_render_lod COMMAND sail server --render --render-lod-px -1 --duration-s 1)
set_tests_properties(cli.server_bad_render_lod PROPERTIES PASS_REGULAR_EXPRESSION
  "--render-lod-px must be a number >= 0, got -1" LABELS unit)
# The level-of-detail bound reaches the renderer: 0 draws every triangle.
add_test(NAME cli.render_full_detail
         COMMAND sail render --world dual_ur5_table --lod-px 0 --out ${CMAKE_CURRENT_BINARY_DIR}/full.png)
set_tests_properties(cli.render_full_detail PROPERTIES PASS_REGULAR_EXPRESSION
  "8340 of 8340 triangles drawn \\(level of detail 0 px\\)" LABELS unit)
add_test(NAME cli.render_coarse
         COMMAND sail render --world dual_ur5_table --lod-px 3 --out ${CMAKE_CURRENT_BINARY_DIR}/coarse.png)
set_tests_properties(cli.render_coarse PROPERTIES PASS_REGULAR_EXPRESSION
  " [0-9]+ of 8340 triangles drawn \\(level of detail 3 px\\)" FAIL_REGULAR_EXPRESSION
  " 8340 of 8340" LABELS unit)
add_test(NAME cli.server_lists_worlds COMMAND sail server --list-worlds)
set_tests_properties(cli.server_lists_worlds PROPERTIES PASS_REGULAR_EXPRESSION "dual_ur5_table" LABELS unit)

# Demonstrations: bad datasets and tasks are refused with a message.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/garbage.hdf5 "not an hdf5 file\n")
add_test(NAME cli.dataset_info_garbage COMMAND sail dataset info ${CMAKE_CURRENT_BINARY_DIR}/garbage.hdf5)
set_tests_properties(cli.dataset_info_garbage PROPERTIES PASS_REGULAR_EXPRESSION "is not an HDF5 file" LABELS unit)
add_test(NAME cli.dataset_info_missing COMMAND sail dataset info /nonexistent/demos.hdf5)
set_tests_properties(cli.dataset_info_missing PROPERTIES PASS_REGULAR_EXPRESSION "does not exist" LABELS unit)
add_test(NAME cli.dataset_merge_one_file
         COMMAND sail dataset merge ${CMAKE_CURRENT_BINARY_DIR}/garbage.hdf5 --out ${CMAKE_CURRENT_BINARY_DIR}/merged.hdf5)
set_tests_properties(cli.dataset_merge_one_file PROPERTIES PASS_REGULAR_EXPRESSION "give at least two datasets to merge" LABELS unit)
add_test(NAME cli.dataset_merge_garbage
         COMMAND sail dataset merge ${CMAKE_CURRENT_BINARY_DIR}/garbage.hdf5 ${CMAKE_CURRENT_BINARY_DIR}/garbage.hdf5
                 --out ${CMAKE_CURRENT_BINARY_DIR}/merged.hdf5)
set_tests_properties(cli.dataset_merge_garbage PROPERTIES PASS_REGULAR_EXPRESSION "garbage.hdf5' is not an HDF5 file" LABELS unit)
add_test(NAME cli.collect_unknown_task COMMAND sail collect --task juggle --out ${CMAKE_CURRENT_BINARY_DIR}/j.hdf5)
set_tests_properties(cli.collect_unknown_task PROPERTIES PASS_REGULAR_EXPRESSION "unknown world 'juggle'" LABELS unit)
add_test(NAME cli.replay_bad_target COMMAND sail replay --dataset x.hdf5 --target sideways)
set_tests_properties(cli.replay_bad_target PROPERTIES PASS_REGULAR_EXPRESSION "--target must be .commanded., .reached. or .both., got .sideways." LABELS unit)
# A dataset collected in a world file of one's own (here Lift under another
# name, so no built-in world has it) replays in that file's world.
file(READ ${CMAKE_SOURCE_DIR}/worlds/lift.yaml lift_world)
string(REPLACE "name: lift\n" "name: lift_elsewhere\n" lift_world "${lift_world}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/lift_elsewhere.yaml "${lift_world}")
set(own_world_demos ${CMAKE_CURRENT_BINARY_DIR}/own_world_demos.hdf5)
add_test(NAME cli.own_world_collect
         COMMAND ${CMAKE_COMMAND} -E env sh -c "rm -f ${own_world_demos} && $<TARGET_FILE:sail> collect --task lift --world ${CMAKE_CURRENT_BINARY_DIR}/lift_elsewhere.yaml --demos 1 --out ${own_world_demos}")
set_tests_properties(cli.own_world_collect PROPERTIES FIXTURES_SETUP own_world_demos LABELS unit)
add_test(NAME cli.replay_in_the_datasets_world_file
         COMMAND sail replay --dataset ${own_world_demos} --target commanded)
set_tests_properties(cli.replay_in_the_datasets_world_file PROPERTIES
  FIXTURES_REQUIRED own_world_demos PASS_REGULAR_EXPRESSION "commanded +1.00 +150 +100%" LABELS unit)
add_test(NAME cli.collect_help COMMAND sail collect --help)
set_tests_properties(cli.collect_help PROPERTIES PASS_REGULAR_EXPRESSION "stacking_cups" LABELS unit)

# `sail eval --speeds`: one evaluation per speed factor, the sweep table and a
# TPR plot; dp (independent of c) runs once, dp_fast at both speeds.
set(sweep_dir ${CMAKE_CURRENT_BINARY_DIR}/eval_speed_sweep)
add_test(NAME cli.eval_speed_sweep_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${sweep_dir})
set_tests_properties(cli.eval_speed_sweep_clean PROPERTIES FIXTURES_SETUP eval_speed_sweep LABELS integration)
add_test(NAME cli.eval_speed_sweep
         COMMAND sail eval --tasks lift --methods dp,dp_fast --scenarios 1 --speeds 0.5,1
                 --transport process --workers 1 --no-video
                 --policies ${CMAKE_SOURCE_DIR}/policy/checkpoints --out ${sweep_dir})
set_tests_properties(cli.eval_speed_sweep PROPERTIES FIXTURES_REQUIRED eval_speed_sweep
  PASS_REGULAR_EXPRESSION "\\| dp \\| [01]/1 \\| [-0-9.]+ \\| [01]/1 \\| [-0-9.]+ \\|\n\\| dp_fast \\| [01]/1 \\| [-0-9.]+ \\| [01]/1 \\| [-0-9.]+ \\|"
  LABELS integration)
add_test(NAME cli.eval_speed_sweep_outputs
         COMMAND ${CMAKE_COMMAND} -E cat ${sweep_dir}/speed_sweep.md ${sweep_dir}/c0.50/results.jsonl ${sweep_dir}/c1.00/results.jsonl ${sweep_dir}/tpr_vs_speed_lift.png ${sweep_dir}/sr_vs_speed_lift.png)
set_tests_properties(cli.eval_speed_sweep_outputs PROPERTIES DEPENDS cli.eval_speed_sweep
  FIXTURES_REQUIRED eval_speed_sweep LABELS integration)
# Its report embeds the plots and links the report of each speed.
add_test(NAME cli.eval_speed_sweep_report COMMAND ${CMAKE_COMMAND} -E cat ${sweep_dir}/report.md)
set_tests_properties(cli.eval_speed_sweep_report PROPERTIES DEPENDS cli.eval_speed_sweep
  FIXTURES_REQUIRED eval_speed_sweep
  PASS_REGULAR_EXPRESSION "!\\[lift: TPR against the speed factor c\\]\\(tpr_vs_speed_lift.png\\)\n!\\[lift: SR against the speed factor c\\]\\(sr_vs_speed_lift.png\\).*\\[c = 0.50\\]\\(c0.50/report.md\\) \\[c = 1.00\\]\\(c1.00/report.md\\)"
  LABELS integration)
# Resuming the c 0.5 records of that sweep at another speed is refused.
add_test(NAME cli.eval_resume_other_speed
         COMMAND sail eval --tasks lift --methods dp_fast --scenarios 1 --speed 0.25
                 --transport process --workers 1 --no-video
                 --policies ${CMAKE_SOURCE_DIR}/policy/checkpoints --out ${sweep_dir}/c0.50)
set_tests_properties(cli.eval_resume_other_speed PROPERTIES DEPENDS cli.eval_speed_sweep_outputs
  FIXTURES_REQUIRED eval_speed_sweep
  PASS_REGULAR_EXPRESSION "recorded with speed 0.5, this run has 0.25" LABELS integration)

# `sail eval` with videos: a video and a film strip per method, and the
# report shows the strip under the video's link.
set(video_dir ${CMAKE_CURRENT_BINARY_DIR}/eval_video)
add_test(NAME cli.eval_video_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${video_dir})
set_tests_properties(cli.eval_video_clean PROPERTIES FIXTURES_SETUP eval_video LABELS integration)
add_test(NAME cli.eval_video
         COMMAND sail eval --tasks lift --methods dp --scenarios 1 --speed 0.5
                 --transport process --workers 1
                 --policies ${CMAKE_SOURCE_DIR}/policy/checkpoints --out ${video_dir})
set_tests_properties(cli.eval_video PROPERTIES FIXTURES_REQUIRED eval_video LABELS integration)
add_test(NAME cli.eval_video_outputs
         COMMAND ${CMAKE_COMMAND} -E cat ${video_dir}/videos/lift_dp.mp4 ${video_dir}/videos/lift_dp.jpg
                 ${video_dir}/report.md)
set_tests_properties(cli.eval_video_outputs PROPERTIES DEPENDS cli.eval_video
  FIXTURES_REQUIRED eval_video
  PASS_REGULAR_EXPRESSION "- \\[lift dp\\]\\(videos/lift_dp.mp4\\)\n\n  !\\[lift dp, six instants of the episode\\]\\(videos/lift_dp.jpg\\)"
  LABELS integration)

# `sail eval --delays-ms`: one evaluation per delay, every method at each
# (dp too), the sweep table and SR and TPR plots.
set(delay_dir ${CMAKE_CURRENT_BINARY_DIR}/eval_delay_sweep)
add_test(NAME cli.eval_delay_sweep_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${delay_dir})
set_tests_properties(cli.eval_delay_sweep_clean PROPERTIES FIXTURES_SETUP eval_delay_sweep LABELS integration)
add_test(NAME cli.eval_delay_sweep
         COMMAND sail eval --tasks lift --methods dp --scenarios 1 --delays-ms 0,200
                 --transport process --workers 1 --no-video
                 --policies ${CMAKE_SOURCE_DIR}/policy/checkpoints --out ${delay_dir})
set_tests_properties(cli.eval_delay_sweep PROPERTIES FIXTURES_REQUIRED eval_delay_sweep
  PASS_REGULAR_EXPRESSION "\\| method \\| 0 ms SR \\| TPR \\| 200 ms SR \\| TPR \\|\n\\| --- \\| --- \\| --- \\| --- \\| --- \\|\n\\| dp \\| [01]/1 \\| [-0-9.]+ \\| [01]/1 \\| [-0-9.]+ \\|"
  LABELS integration)
add_test(NAME cli.eval_delay_sweep_outputs
         COMMAND ${CMAKE_COMMAND} -E cat ${delay_dir}/delay_sweep.md ${delay_dir}/d0ms/results.jsonl ${delay_dir}/d200ms/results.jsonl ${delay_dir}/tpr_vs_delay_lift.png ${delay_dir}/sr_vs_delay_lift.png)
set_tests_properties(cli.eval_delay_sweep_outputs PROPERTIES DEPENDS cli.eval_delay_sweep
  FIXTURES_REQUIRED eval_delay_sweep LABELS integration)
add_test(NAME cli.eval_two_sweeps COMMAND sail eval --speeds 0.5 --delays-ms 0)
set_tests_properties(cli.eval_two_sweeps PROPERTIES PASS_REGULAR_EXPRESSION "one setting at a time" LABELS unit)

# A --teb-pos-m list sweeps guidance's tracking-error bound: the guided
# method at each bound, dp once.
set(teb_dir ${CMAKE_CURRENT_BINARY_DIR}/eval_teb_sweep)
add_test(NAME cli.eval_teb_sweep_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${teb_dir})
set_tests_properties(cli.eval_teb_sweep_clean PROPERTIES FIXTURES_SETUP eval_teb_sweep LABELS integration)
add_test(NAME cli.eval_teb_sweep
         COMMAND sail eval --tasks lift --methods dp,sail --scenarios 1 --teb-pos-m 0.01,0.04
                 --transport process --workers 1 --no-video
                 --policies ${CMAKE_SOURCE_DIR}/policy/checkpoints --out ${teb_dir})
set_tests_properties(cli.eval_teb_sweep PROPERTIES FIXTURES_REQUIRED eval_teb_sweep
  PASS_REGULAR_EXPRESSION "\\| method \\| TEB 0.010 m SR \\| TPR \\| TEB 0.040 m SR \\| TPR \\|\n\\| --- \\| --- \\| --- \\| --- \\| --- \\|\n\\| dp \\| [01]/1 \\| [-0-9.]+ \\| [01]/1 \\| [-0-9.]+ \\|\n\\| sail \\| [01]/1 \\| [-0-9.]+ \\| [01]/1 \\| [-0-9.]+ \\|"
  LABELS integration)
add_test(NAME cli.eval_teb_sweep_outputs
         COMMAND ${CMAKE_COMMAND} -E cat ${teb_dir}/teb_sweep.md ${teb_dir}/teb0.010m/results.jsonl
                 ${teb_dir}/teb0.040m/results.jsonl ${teb_dir}/teb0.040m/results.settings.json
                 ${teb_dir}/tpr_vs_teb_lift.png)
set_tests_properties(cli.eval_teb_sweep_outputs PROPERTIES DEPENDS cli.eval_teb_sweep
  FIXTURES_REQUIRED eval_teb_sweep PASS_REGULAR_EXPRESSION "\"teb_pos_m\": 0.04"
  LABELS integration)

# The paper's protocol on Lift: a delay of 4 actions, per task c and gains.
# The main job with its defaults (Lift, c 0.5, 100 ms, DP-Fast against SAIL),
# cut to one scenario and run in process.
set(demo_dir ${CMAKE_CURRENT_BINARY_DIR}/demo_default)
add_test(NAME cli.demo_default_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${demo_dir})
set_tests_properties(cli.demo_default_clean PROPERTIES FIXTURES_SETUP demo_default LABELS integration)
add_test(NAME cli.demo_default
         COMMAND sail demo --seeds 1 --transport process --workers 1
                 --policies ${CMAKE_SOURCE_DIR}/policy/checkpoints --out ${demo_dir})
set_tests_properties(cli.demo_default PROPERTIES FIXTURES_REQUIRED demo_default
  PASS_REGULAR_EXPRESSION "\\| method \\| lift SR .*\\| dp_fast \\| [01]/1 \\|.*\\| sail \\| [01]/1 \\|"
  LABELS integration)

set(paper_dir ${CMAKE_CURRENT_BINARY_DIR}/eval_paper)
add_test(NAME cli.eval_paper_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${paper_dir})
set_tests_properties(cli.eval_paper_clean PROPERTIES FIXTURES_SETUP eval_paper LABELS integration)
add_test(NAME cli.eval_paper
         COMMAND sail eval --protocol paper --tasks lift --methods dp,sail --scenarios 1
                 --transport process --workers 1 --no-video
                 --policies ${CMAKE_SOURCE_DIR}/policy/checkpoints --out ${paper_dir})
set_tests_properties(cli.eval_paper PROPERTIES FIXTURES_REQUIRED eval_paper
  PASS_REGULAR_EXPRESSION "\\| dp \\| [01]/1 \\|.*\\| sail \\| [01]/1 \\|" LABELS integration)
add_test(NAME cli.eval_paper_report COMMAND ${CMAKE_COMMAND} -E cat ${paper_dir}/report.md)
set_tests_properties(cli.eval_paper_report PROPERTIES DEPENDS cli.eval_paper
  FIXTURES_REQUIRED eval_paper
  PASS_REGULAR_EXPRESSION "the paper protocol .*the delay is the 4 actions.* lift c 0.20, SAIL gains 3000:0.5, CFG w 1.0, TEB 0.020 m / 0.050 rad"
  LABELS integration)
# Tasks the paper has no values for, and a run whose delay leaves SAIL's
# guided actions stale, are refused before any episode.
add_test(NAME cli.eval_paper_unknown_task
         COMMAND sail eval --protocol paper --tasks stacking_cups --methods sail --scenarios 1
                 --transport process --workers 1 --no-video --out ${paper_dir}/cups)
set_tests_properties(cli.eval_paper_unknown_task PROPERTIES
  PASS_REGULAR_EXPRESSION "protocol 'paper' has no settings for task 'stacking_cups'" LABELS unit)
add_test(NAME cli.eval_stale_guidance
         COMMAND sail eval --tasks lift --methods sail --scenarios 1 --speed 0.25 --delay-ms 100
                 --transport process --workers 1 --no-video --out ${paper_dir}/stale)
set_tests_properties(cli.eval_stale_guidance PROPERTIES
  PASS_REGULAR_EXPRESSION "lift / sail: method 'sail': the planned delay of 100 ms spans 8 action intervals"
  LABELS unit)
add_test(NAME cli.eval_delay_sweep_stale_guidance
         COMMAND sail eval --tasks lift --methods dp,sail --scenarios 1 --delays-ms 0,200
                 --transport process --workers 1 --no-video --out ${paper_dir}/stale_sweep)
set_tests_properties(cli.eval_delay_sweep_stale_guidance PROPERTIES
  PASS_REGULAR_EXPRESSION "spans 8 action intervals" FAIL_REGULAR_EXPRESSION "eval \\["
  LABELS unit)
add_test(NAME cli.eval_bad_protocol COMMAND sail eval --protocol papre --out ${paper_dir}/bad)
set_tests_properties(cli.eval_bad_protocol PROPERTIES
  PASS_REGULAR_EXPRESSION "protocol 'papre': no file .*known: fixed-delay, paper" LABELS unit)

# `sail train --rollout-every`: the learning curve gets the success of
# rollouts of the checkpoint, and the best checkpoint is kept.
set(train_dir ${CMAKE_CURRENT_BINARY_DIR}/train_curve)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/tiny_policy.yaml
     "obs_keys: [robot0_eef_pos, object]\npred_horizon: 8\ncond_horizon: 2\ndown_dims: [32, 64]\nstep_embed_dim: 32\nbatch_size: 16\nwarmup_steps: 5\nval_every: 10\ncheckpoint_every: 0\nthreads: 1\naction_source: commanded\n")
add_test(NAME cli.train_curve_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${train_dir})
set_tests_properties(cli.train_curve_clean PROPERTIES FIXTURES_SETUP train_curve LABELS integration)
add_test(NAME cli.train_curve_collect
         COMMAND sail collect --task lift --demos 3 --out ${train_dir}/lift.hdf5)
set_tests_properties(cli.train_curve_collect PROPERTIES FIXTURES_REQUIRED train_curve
  FIXTURES_SETUP train_curve_data LABELS integration)
add_test(NAME cli.train_curve
         COMMAND sail train --dataset ${train_dir}/lift.hdf5 --config ${CMAKE_CURRENT_BINARY_DIR}/tiny_policy.yaml
                 --steps 20 --rollout-every 10 --rollout-episodes 1 --out ${train_dir}/ckpt)
set_tests_properties(cli.train_curve PROPERTIES FIXTURES_REQUIRED "train_curve;train_curve_data"
  FIXTURES_SETUP train_curve_ckpt
  PASS_REGULAR_EXPRESSION "every 10 steps, 1 rollouts \\(dp, c 1.00, delay 0 ms, seeds 500..\\).*best rollouts [01].00 at step [12]0 -> .*/best"
  LABELS integration)
add_test(NAME cli.train_curve_outputs
         COMMAND ${CMAKE_COMMAND} -E cat ${train_dir}/ckpt/loss.csv ${train_dir}/ckpt/loss.png
                 ${train_dir}/ckpt/best/model.pt ${train_dir}/ckpt/best/best.json)
set_tests_properties(cli.train_curve_outputs PROPERTIES
  FIXTURES_REQUIRED "train_curve;train_curve_data;train_curve_ckpt"
  PASS_REGULAR_EXPRESSION "step,loss,val_loss,learning_rate,success\n10,[^\n]*,(0|1|0\\.[0-9]+)\n" LABELS integration)
# ACT through the same commands: `backbone: act` in the training config,
# rollouts in training by ACT (temporal ensembling), the ACT methods in
# `sail rollout`, and a diffusion checkpoint refused by them.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/tiny_act.yaml
     "backbone: act\nact: {hidden_dim: 32, heads: 4, encoder_layers: 1, decoder_layers: 1, feedforward_dim: 64, latent_dim: 8}\nobs_keys: [robot0_eef_pos, object]\nobs_horizon: 1\npred_horizon: 8\ncond_horizon: 0\nbatch_size: 16\nwarmup_steps: 5\nval_every: 10\ncheckpoint_every: 0\nthreads: 1\naction_source: commanded\n")
add_test(NAME cli.train_act
         COMMAND sail train --dataset ${train_dir}/lift.hdf5 --config ${CMAKE_CURRENT_BINARY_DIR}/tiny_act.yaml
                 --steps 20 --rollout-every 20 --rollout-episodes 1 --out ${train_dir}/act)
set_tests_properties(cli.train_act PROPERTIES FIXTURES_REQUIRED "train_curve;train_curve_data"
  FIXTURES_SETUP train_act
  PASS_REGULAR_EXPRESSION "train: act policy, task lift.*every 20 steps, 1 rollouts \\(act, c 1.00"
  LABELS integration)
add_test(NAME cli.rollout_act_fast
         COMMAND sail rollout --policy ${train_dir}/act --method act_fast --speed 0.5 --seeds 1)
set_tests_properties(cli.rollout_act_fast PROPERTIES
  FIXTURES_REQUIRED "train_curve;train_curve_data;train_act"
  PASS_REGULAR_EXPRESSION "act_fast" FAIL_REGULAR_EXPRESSION "rror" LABELS integration)
add_test(NAME cli.rollout_act_refuses_a_diffusion_policy
         COMMAND sail rollout --policy ${train_dir}/ckpt --method act --seeds 1)
set_tests_properties(cli.rollout_act_refuses_a_diffusion_policy PROPERTIES
  FIXTURES_REQUIRED "train_curve;train_curve_data;train_curve_ckpt"
  PASS_REGULAR_EXPRESSION "method 'act' runs a policy with the act backbone, this one has the diffusion backbone"
  LABELS integration)
include(bad_inputs.cmake)
