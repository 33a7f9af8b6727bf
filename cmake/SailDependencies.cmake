# Every third-party dependency, found through its own CMake config or
# pkg-config. scripts/install-deps.sh installs them on Debian 12.

find_package(PkgConfig REQUIRED)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(orocos_kdl REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(assimp REQUIRED)
find_package(meshoptimizer REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(CycloneDDS REQUIRED)
# The iceoryx C binding Debian's Cyclone is built with: its headers, for
# reading a fixed-size sample in its shared-memory chunk (protocol/src/dds.cc).
find_package(iceoryx_binding_c REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(OpenGL REQUIRED COMPONENTS EGL OpenGL)

pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
pkg_check_modules(CONSOLE_BRIDGE REQUIRED IMPORTED_TARGET console_bridge)
pkg_check_modules(TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
# Double-precision Bullet; defines BT_USE_DOUBLE_PRECISION for its users.
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)

# orocos-kdl's config sets variables, not an imported target: wrap it.
add_library(sail_kdl INTERFACE)
target_include_directories(sail_kdl SYSTEM INTERFACE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(sail_kdl INTERFACE ${orocos_kdl_LIBRARIES} Eigen3::Eigen)

if(SAIL_BUILD_TESTS)
  find_package(GTest REQUIRED)
  find_program(SAIL_CHECK_URDF check_urdf REQUIRED)
  # ROS 2's interface tools (Debian's rosidl-core, rosidl-tools, ament-cmake):
  # tests/protocol/ros builds protocol/ros/sail_msgs with them. Debian's
  # python3, which has their modules.
  find_program(SAIL_ROSIDL rosidl)
  find_program(SAIL_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(NOT SAIL_ROSIDL OR NOT SAIL_PYTHON3)
    message(FATAL_ERROR "The tests need ROS 2's interface tools (rosidl, ament) and Debian's "
                        "/usr/bin/python3: run scripts/install-deps.sh (it installs rosidl-core, "
                        "rosidl-tools and ament-cmake), or configure with -DSAIL_BUILD_TESTS=OFF")
  endif()
endif()
if(SAIL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# LibTorch (Debian's libtorch-dev). Only policy/ links it, behind a narrow
# interface, because one translation unit with <torch/torch.h> costs ~22 s.
find_package(Torch REQUIRED)
