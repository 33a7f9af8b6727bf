#!/usr/bin/env bash
# Installs every Debian 12 package sail-sim needs to build, test and run.
# Idempotent: when everything is present it only checks and exits quickly.
# Runs `apt-get update` once, only when something is missing.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config clang-format
  # physics, math, robot description
  libbullet-dev libbullet-extras-dev libeigen3-dev liburdfdom-dev liburdfdom-tools
  liborocos-kdl-dev
  # meshes, images, video
  libassimp-dev libopencv-dev libmeshoptimizer-dev
  # headless rendering (Mesa's software EGL path works without a GPU)
  libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri libgles-dev
  # middleware
  cyclonedds-dev cyclonedds-tools
  # learning
  libtorch-dev libopenblas0-pthread
  # configuration, CLI, logging, data
  libyaml-cpp-dev libcli11-dev libspdlog-dev nlohmann-json3-dev libhdf5-dev libtinyxml2-dev
  # tests and benchmarks; clang and its libFuzzer runtime for fuzz/
  libgtest-dev libgmock-dev libbenchmark-dev clang libclang-rt-14-dev
  # network namespaces standing in for a second host (remote eval worker test)
  iproute2
  # the iceoryx RouDi daemon of DDS shared memory (--shm, scripts/shm.sh),
  # and the C binding's headers, to read a sample in its chunk
  iceoryx libiceoryx-binding-c-dev
  # keys for a secured evaluation channel (scripts/make-eval-keys.sh), and
  # SHA-256 digests of checkpoint weights
  openssl libssl-dev
  # ROS 2's interface tools: tests/protocol/ros builds protocol/ros/sail_msgs
  # with them (Debian 12 has no rclcpp or rmw)
  rosidl-core rosidl-tools ament-cmake
  # Slurm, for `sail eval --slurm` and its test against a one-node cluster
  # (scripts/slurm/local-cluster.sh)
  slurmctld slurmd slurm-client munge
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} missing packages: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "install-deps: done"
