# The policies (diffusion and ACT): schedule, normaliser, training windows (no LibTorch),
# and the LibTorch model, inference and training (LibTorch only in src/).
sail_add_library(sail_policy
  SOURCES src/action_encoding.cc src/action_frame.cc src/observation_keys.cc src/waypoints.cc src/noise_schedule.cc src/normalizer.cc src/config.cc src/training_set.cc src/learning_curve.cc
          src/checkpoint.cc src/model.cc src/diffusion_policy.cc src/torchscript_policy.cc src/trainer.cc src/probe.cc src/bid.cc src/act_model.cc src/network.cc src/act_policy.cc
  PUBLIC_DEPS sail_common sail_dataset Eigen3::Eigen
  PRIVATE_DEPS ${TORCH_LIBRARIES} sail_plot nlohmann_json::nlohmann_json OpenSSL::Crypto
    ${CMAKE_DL_LIBS})
