#!/usr/bin/env bash
# The README's main-job command: installs dependencies, builds, and runs the
# main job on its default world: `sail demo` (DP-Fast against SAIL on Franka
# Lift with the shipped checkpoints, ten scenarios, lockstep servers driven
# over DDS, a modelled 100 ms delay). Outputs in out/demo/<task>_c<speed>_<delay>ms/
# (report.md, tables, results.jsonl, videos/).
# usage: scripts/run.sh [sail demo options]   e.g. --seeds 3, --world stacking_cups
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh release
build/release/cli/sail demo "$@"
