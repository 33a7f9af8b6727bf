# Demonstration datasets: the robomimic HDF5 layout, written per demo.
find_package(HDF5 REQUIRED COMPONENTS C)
sail_add_library(sail_dataset
  SOURCES src/dataset.cc
  PUBLIC_DEPS sail_common Eigen3::Eigen
  PRIVATE_DEPS ${HDF5_C_LIBRARIES} spdlog::spdlog nlohmann_json::nlohmann_json)
target_include_directories(sail_dataset PRIVATE ${HDF5_C_INCLUDE_DIRS})
