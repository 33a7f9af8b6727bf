#!/usr/bin/env bash
# Configures and builds one configuration of sail-sim.
# usage: scripts/build.sh [release|asan]   (default release; output in build/<config>)
set -euo pipefail
cd "$(dirname "$0")/.."
config=${1:-release}
case "$config" in
  release) flags=(-DCMAKE_BUILD_TYPE=Release) ;;
  # Line tables only (-g1): a sanitizer report still names file and line, and
  # Eigen's and LibTorch's templates compile about a third faster than with
  # full debug info (-g), with objects a third the size.
  asan) flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DSAIL_SANITIZE=ON -DSAIL_BUILD_BENCHMARKS=OFF
               "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG"
               "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG") ;;
  *) echo "build.sh: unknown configuration '$config' (release or asan)" >&2; exit 2 ;;
esac
cmake -S . -B "build/$config" -G Ninja -DSAIL_WERROR=ON "${flags[@]}" >/dev/null
cmake --build "build/$config" -j2
