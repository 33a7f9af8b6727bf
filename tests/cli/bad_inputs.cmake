# The mutation test of issue 34: each input that crashed `sail` or was
# accepted silently, made by mutating a shipped file (or written out where
# the case is its structure), run through the real `sail` command that reads
# it. Each must end in a clean error exit whose message names the input and
# says what is wrong (expect_clean_error.sh).
set(BAD ${CMAKE_CURRENT_BINARY_DIR}/bad_inputs)
file(MAKE_DIRECTORY ${BAD})
set(EXPECT_CLEAN_ERROR ${CMAKE_CURRENT_SOURCE_DIR}/expect_clean_error.sh)

# sail_replace_first(OUT TEXT FROM TO WHAT): TEXT with its first FROM made TO;
# a FROM that is not there (the shipped file changed) stops the configure.
function(sail_replace_first out text from to what)
  string(FIND "${text}" "${from}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "bad input ${what}: '${from}' is no longer in the file it mutates")
  endif()
  string(LENGTH "${from}" n)
  string(SUBSTRING "${text}" 0 ${at} head)
  math(EXPR rest "${at} + ${n}")
  string(SUBSTRING "${text}" ${rest} -1 tail)
  set(${out} "${head}${to}${tail}" PARENT_SCOPE)
endfunction()

# sail_bad_input(NAME INPUT REGEX ARGS...): `sail ARGS...` must refuse INPUT.
function(sail_bad_input name input regex)
  add_test(NAME cli.bad_input.${name} COMMAND ${EXPECT_CLEAN_ERROR} ${input} ${regex} --
                                              $<TARGET_FILE:sail> ${ARGN})
  set_tests_properties(cli.bad_input.${name} PROPERTIES LABELS unit)
endfunction()

# ---------------------------------------------------------------- worlds
# Served by `sail server`: an accepted world would serve for 0.5 s and exit 0.
file(READ ${PROJECT_SOURCE_DIR}/worlds/lift.yaml LIFT)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/worlds/lift.yaml)
function(sail_bad_world name from to regex)
  sail_replace_first(text "${LIFT}" "${from}" "${to}" world_${name})
  file(WRITE ${BAD}/world_${name}.yaml "${text}")
  sail_bad_input(world_${name} ${BAD}/world_${name}.yaml "${regex}" server --world
                 ${BAD}/world_${name}.yaml --duration-s 0.5)
endfunction()
function(sail_bad_world_text name text regex)
  file(WRITE ${BAD}/world_${name}.yaml "${text}")
  sail_bad_input(world_${name} ${BAD}/world_${name}.yaml "${regex}" server --world
                 ${BAD}/world_${name}.yaml --duration-s 0.5)
endfunction()
string(REPEAT "a" 65500 LONG_NAME)
set(ROBOT "robots: [{name: panda, robot: franka_panda}]\n")
# The crashers.
sail_bad_world(solver_iterations_zero "solver_iterations: 50" "solver_iterations: 0" "solver_iterations must be in 1..10000, got 0")
sail_bad_world(solver_iterations_negative "solver_iterations: 50" "solver_iterations: -3" "solver_iterations must be in 1..10000, got -3")
sail_bad_world(name_65500_characters "name: lift" "name: ${LONG_NAME}" "world name .* \\(65500 characters\\) must be 1 to 63")
sail_bad_world(name_empty "name: lift" "name: \"\"" "world name .. \\(0 characters\\) must be 1 to 63")
sail_bad_world(name_with_slash "name: lift" "name: a/b" "world name 'a/b' .* must be 1 to 63")
sail_bad_world(robots_as_map "  - name: panda" "    name: panda" "'robots' must be a list")
sail_bad_world(objects_as_map "  - name: cube" "    name: cube" "'objects' must be a list")
sail_bad_world_text(scenery_as_map "name: w\n${ROBOT}scenery: {name: t, shape: {box: [1, 1, 1]}}\n" "'scenery' must be a list")
sail_bad_world_text(cameras_as_map "name: w\n${ROBOT}cameras: {name: c, look_at: {eye: [1, 0, 1], target: [0, 0, 0]}}\n" "'cameras' must be a list")
sail_bad_input(world_is_a_directory ${BAD} "is not a file \\(a directory\\?\\)" server --world ${BAD} --duration-s 0.5)
# The silently accepted.
sail_bad_world(duplicate_key "t_max_s: 20.0" "t_max_s: 20.0\nt_max_s: 5.0" "line 9: field 't_max_s' appears twice")
sail_bad_world(unknown_key "t_max_s: 20.0" "t_max_s: 20.0\nt_max: 5.0" "line 9: unknown field 't_max'")
sail_bad_world(color_outside_0_1 "color: [0.85, 0.15, 0.12, 1.0]" "color: [1.85, 0.15, 0.12, 1.0]" "'cube' color components must be in")
sail_bad_world(pose_1e12 "pose: {xyz: [0.5, 0.0, 0.025]}" "pose: {xyz: [1e12, 0.0, 0.025]}" "'cube' pose is 1e\\+12 m from the world origin")
sail_bad_world(pose_1e308 "pose: {xyz: [0.4, 0.0, -0.025]}" "pose: {xyz: [0.4, 1e308, -0.025]}" "'table' pose is inf m from the world origin")
sail_bad_world(size_infinite "shape: {box: [0.05, 0.05, 0.05]}" "shape: {box: [.inf, 0.05, 0.05]}" "field 'box' is not finite")
sail_bad_world(mass_nan "mass_kg: 0.1" "mass_kg: .nan" "'cube' mass_kg must be positive .*got nan")
sail_bad_world(friction_infinite "friction: 1.0" "friction: .inf" "friction must be in .*got inf")
sail_bad_world(floor_height_nan "floor_z_m: -0.75" "floor_z_m: .nan" "floor_z_m must be in .*got nan")
sail_bad_world_text(scenery_a_number "name: w\n${ROBOT}scenery: 5\n" "'scenery' must be a list .*got a single value")
sail_bad_world(camera_eye_at_target "target: [0.45, 0.0, 0.08]" "target: [1.45, 0.0, 0.85]" "camera 'front' looks at its own eye")
sail_bad_world(camera_on_missing_link "link: panda_hand}" "link: panda_thumb}" "link 'panda_thumb', which robot 'panda' does not have")
sail_bad_world(unknown_texture "texture: wood" "texture: marble" "unknown texture 'marble'")
sail_bad_world(solver_iterations_1e9 "solver_iterations: 50" "solver_iterations: 1000000000" "solver_iterations must be in 1..10000, got 1000000000")
sail_bad_world(control_period_1e9 "control_period_ticks: 2" "control_period_ticks: 1000000000" "control_period_ticks must be in 1..1000, got 1000000000")

# ---------------------------------------------------------------- URDFs
# Loaded by `sail model`, from a copy of the Franka's folder (its meshes linked).
file(READ ${PROJECT_SOURCE_DIR}/robots/franka_panda/franka_panda.urdf PANDA)
file(READ ${PROJECT_SOURCE_DIR}/robots/franka_panda/robot.yaml PANDA_YAML)
# The copies are written at configure time (as every input here): configure
# again when their source changes.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/robots/franka_panda/franka_panda.urdf
             ${PROJECT_SOURCE_DIR}/robots/franka_panda/robot.yaml)
function(sail_bad_urdf name from to regex)
  set(dir ${BAD}/urdf_${name})
  file(MAKE_DIRECTORY ${dir})
  if(NOT EXISTS ${dir}/meshes)
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/robots/franka_panda/meshes ${dir}/meshes SYMBOLIC)
  endif()
  file(WRITE ${dir}/robot.yaml "${PANDA_YAML}")
  sail_replace_first(text "${PANDA}" "${from}" "${to}" urdf_${name})
  file(WRITE ${dir}/franka_panda.urdf "${text}")
  sail_bad_input(urdf_${name} ${dir}/franka_panda.urdf "${regex}" model --robot ${dir}/robot.yaml)
endfunction()
sail_bad_urdf(mass_minus_1e308 "<mass value=\"2.92\"/>" "<mass value=\"-1e308\"/>" "link 'panda_link0': <mass value> must be in \\(0, 10000\\] kg, got -1e\\+308")
sail_bad_urdf(mass_negative "<mass value=\"2.92\"/>" "<mass value=\"-2\"/>" "<mass value> must be in \\(0, 10000\\] kg, got -2")
sail_bad_urdf(mass_nan "<mass value=\"2.92\"/>" "<mass value=\"nan\"/>" "line 10: <mass value=.nan.>: 'nan' is not a finite number")
sail_bad_urdf(mass_infinite "<mass value=\"2.92\"/>" "<mass value=\"inf\"/>" "line 10: <mass value=.inf.>: 'inf' is not a finite number")
sail_bad_urdf(mass_zero "<mass value=\"2.92\"/>" "<mass value=\"0\"/>" "<mass value> must be in \\(0, 10000\\] kg, got 0")
sail_bad_urdf(joint_origin_minus_1e308 "<origin xyz=\"0 0 0.333\"" "<origin xyz=\"0 0 -1e308\"" "joint 'panda_joint1': <origin> is inf m away")
sail_bad_urdf(inertia_negative "ixx=\"0.0106823333333333\"" "ixx=\"-0.0106823333333333\"" "<inertia> is not positive definite")
sail_bad_urdf(inertia_nan "ixx=\"0.0106823333333333\"" "ixx=\"nan\"" "line 11: <inertia ixx=.nan.>: 'nan' is not a finite number")
sail_bad_urdf(inertia_triangle "izz=\"0.011826\"" "izz=\"0.5\"" "<inertia> violates the triangle inequality")
sail_bad_urdf(size_zero "<cylinder radius=\"0.11\" length=\"0.03\"/>" "<cylinder radius=\"0\" length=\"0.03\"/>" "<collision> geometry sizes .* must be positive and finite")
sail_bad_urdf(geometry_missing "<geometry><cylinder radius=\"0.11\" length=\"0.03\"/></geometry>" "<geometry></geometry>" "line 23, link 'panda_link0': a <collision> needs a <geometry> with one shape, it has 0")
sail_bad_urdf(mesh_path_empty "filename=\"meshes/panda_link0_accent.obj\"" "filename=\"\"" "a mesh has an empty filename")
sail_bad_urdf(mesh_path_etc_passwd "filename=\"meshes/panda_link0_accent.obj\"" "filename=\"file:///etc/passwd\"" "mesh 'file:///etc/passwd' is outside the robot's folder")
sail_bad_urdf(mesh_path_parent "filename=\"meshes/panda_link0_accent.obj\"" "filename=\"../../ur5e/meshes/base.obj\"" "mesh '../../ur5e/meshes/base.obj' is outside the robot's folder")

# sail_bad_corrupted(NAME INPUT REGEX MODE SOURCE TARGET ARGS...): like
# sail_bad_input, with TARGET first written as SOURCE corrupted by MODE.
function(sail_bad_corrupted name input regex mode source target)
  add_test(NAME cli.bad_input.${name}
           COMMAND ${EXPECT_CLEAN_ERROR} ${input} ${regex} --corrupt ${mode} ${source} ${target}
                   -- $<TARGET_FILE:sail> ${ARGN})
  set_tests_properties(cli.bad_input.${name} PROPERTIES LABELS unit)
endfunction()

# ---------------------------------------------------------------- datasets
# One scripted Lift demo (about 1 s), then zeroed blocks and flipped bits,
# which HDF5's Fletcher-32 checksums catch, through `sail dataset info` and
# `sail train`.
set(GOOD_DATASET ${BAD}/one_demo.hdf5)
add_test(NAME cli.bad_input.dataset_fixture
         COMMAND sh -c "rm -f '${GOOD_DATASET}' && '$<TARGET_FILE:sail>' collect --task lift --demos 1 --out '${GOOD_DATASET}'")
set_tests_properties(cli.bad_input.dataset_fixture PROPERTIES FIXTURES_SETUP sail_one_demo LABELS unit)
foreach(mode zero-block flip-bit)
  sail_bad_corrupted(dataset_info_${mode} ${BAD}/info_${mode}.hdf5
                     "dataset '.*info_${mode}.hdf5' demo_0: array '.*' cannot be" ${mode}
                     ${GOOD_DATASET} ${BAD}/info_${mode}.hdf5 dataset info ${BAD}/info_${mode}.hdf5)
  sail_bad_corrupted(dataset_train_${mode} ${BAD}/train_${mode}.hdf5
                     "dataset '.*train_${mode}.hdf5' demo_0: array '.*' cannot be" ${mode}
                     ${GOOD_DATASET} ${BAD}/train_${mode}.hdf5 train --dataset ${BAD}/train_${mode}.hdf5
                     --config ${PROJECT_SOURCE_DIR}/policy/configs/lift_commanded.yaml
                     --out ${BAD}/train_${mode}_out)
  set_tests_properties(cli.bad_input.dataset_info_${mode} cli.bad_input.dataset_train_${mode}
                       PROPERTIES FIXTURES_REQUIRED sail_one_demo)
endforeach()
sail_bad_input(dataset_overread ${PROJECT_SOURCE_DIR}/tests/data/fuzz/dataset_overread.hdf5
               "array 'actions' holds no numbers" dataset info
               ${PROJECT_SOURCE_DIR}/tests/data/fuzz/dataset_overread.hdf5)
# Collecting again onto an existing file is refused (it used to truncate it).
sail_bad_input(collect_onto_existing_file ${GOOD_DATASET} "already exists" collect --task lift
               --demos 1 --out ${GOOD_DATASET})
set_tests_properties(cli.bad_input.collect_onto_existing_file PROPERTIES
                     FIXTURES_REQUIRED sail_one_demo)

# ---------------------------------------------------------------- checkpoints
# Copies of the shipped Lift checkpoint, run by `sail rollout`.
set(SHIPPED ${PROJECT_SOURCE_DIR}/policy/checkpoints)
file(READ ${SHIPPED}/lift_commanded/policy.json LIFT_META)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${SHIPPED}/lift_commanded/policy.json)
function(sail_checkpoint_copy name meta)
  set(dir ${BAD}/checkpoint_${name})
  file(MAKE_DIRECTORY ${dir})
  file(WRITE ${dir}/policy.json "${meta}")
  file(COPY_FILE ${SHIPPED}/lift_commanded/model.pt ${dir}/model.pt ONLY_IF_DIFFERENT)
endfunction()
function(sail_bad_checkpoint name meta regex)
  sail_checkpoint_copy(${name} "${meta}")
  sail_bad_input(checkpoint_${name} ${BAD}/checkpoint_${name} "${regex}" rollout --policy
                 ${BAD}/checkpoint_${name} --method dp --seeds 1)
endfunction()
sail_replace_first(meta "${LIFT_META}" "\"down_dims\": [\n      64,\n      128,\n      256\n    ]"
                   "\"down_dims\": [64, 128, 1048576]" checkpoint_down_dims)
sail_bad_checkpoint(down_dims_1048576 "${meta}" "down_dims entries must be in \\[1, 4096\\], got 1048576")
sail_replace_first(meta "${LIFT_META}" "\"train_diffusion_steps\": 100"
                   "\"train_diffusion_steps\": 2000000000" checkpoint_steps)
sail_bad_checkpoint(train_diffusion_steps_2e9 "${meta}" "train_diffusion_steps must be in \\[1, 10000\\], got 2000000000")
# Another checkpoint's weights beside this policy.json.
sail_checkpoint_copy(swapped_weights "${LIFT_META}")
file(COPY_FILE ${SHIPPED}/lift_reached/model.pt ${BAD}/checkpoint_swapped_weights/model.pt)
sail_bad_input(checkpoint_swapped_weights ${BAD}/checkpoint_swapped_weights
               "model.pt is not the file its policy.json was written with" rollout --policy
               ${BAD}/checkpoint_swapped_weights --method dp --seeds 1)
# Flipped weights, and corrupt TorchScript code with the digest checked and
# with none recorded (LibTorch's parser then dies in the child process).
sail_checkpoint_copy(flipped_weights "${LIFT_META}")
sail_bad_corrupted(checkpoint_flipped_weights_run ${BAD}/checkpoint_flipped_weights
                   "model.pt is not the file its policy.json was written with" flip-bit
                   ${SHIPPED}/lift_commanded/model.pt ${BAD}/checkpoint_flipped_weights/model.pt
                   rollout --policy ${BAD}/checkpoint_flipped_weights --method dp --seeds 1)
sail_checkpoint_copy(bad_code "${LIFT_META}")
sail_bad_corrupted(checkpoint_bad_code_run ${BAD}/checkpoint_bad_code
                   "model.pt is not the file its policy.json was written with" bad-code
                   ${SHIPPED}/lift_commanded/model.pt ${BAD}/checkpoint_bad_code/model.pt
                   rollout --policy ${BAD}/checkpoint_bad_code --method dp --seeds 1)
string(REGEX REPLACE "\"weights_sha256\": \"[0-9a-f]+\"" "\"weights_sha256\": \"\"" undigested
       "${LIFT_META}")
sail_checkpoint_copy(bad_code_undigested "${undigested}")
sail_bad_corrupted(checkpoint_bad_code_undigested_run ${BAD}/checkpoint_bad_code_undigested
                   "model.pt' crashed LibTorch's reader|model.pt does not match policy.json or is corrupt" bad-code
                   ${SHIPPED}/lift_commanded/model.pt ${BAD}/checkpoint_bad_code_undigested/model.pt
                   rollout --policy ${BAD}/checkpoint_bad_code_undigested --method dp --seeds 1)

# ---------------------------------------------------------------- latency
file(WRITE ${BAD}/histogram_120s.txt "# seconds\n0.081\n120\n")
file(WRITE ${BAD}/latency_120s.yaml "inference: \"histogram=histogram_120s.txt\"\n")
sail_bad_input(latency_histogram_120s ${BAD}/histogram_120s.txt
               "line 3: 120 s is outside \\[0, 60\\] s" server --world lift --latency
               ${BAD}/latency_120s.yaml --duration-s 0.5)
file(WRITE ${BAD}/latency_complex_key.yaml "? {state: 1}\n: \"fixed_s=0.01\"\n")
sail_bad_input(latency_complex_key ${BAD}/latency_complex_key.yaml "must be a plain word" server
               --world lift --latency ${BAD}/latency_complex_key.yaml --duration-s 0.5)
sail_bad_input(latency_command_1e9 command "latency of stream 'command': fixed delay must be in \\[0, 60\\] s"
               server --world lift --command-latency fixed_s=1e9 --duration-s 0.5)
