#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, libFuzzer + AddressSanitizer + UBSan,
# in build/fuzz), writes their seed corpora from the shipped files, and runs
# each target for a bounded time. A crash, sanitizer report, leak in our code,
# hang (> 10 s on one input) or single allocation over 2 GiB is a finding: its
# input is kept in build/fuzz/findings/<target>/ and the script exits 1.
#
# usage: scripts/fuzz.sh [--seconds N] [--jobs J] [TARGET...]
#   --seconds N  time per target (default 600; CI runs 30)
#   --jobs J     targets run at once (default 1)
#   TARGET       world urdf dataset checkpoint_json checkpoint_weights
#                latency_config latency_histogram joint_command served_command
#                (default: all)
# The corpus of each target (build/fuzz/corpus/<target>) is kept between runs,
# so repeated runs are one long campaign. Each run appends a line per target
# to build/fuzz/campaigns.tsv: date, target, seconds, executions, corpus
# entries, coverage, result. docs/fuzzing.md records the campaigns so far.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

seconds=600
jobs=1
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    -h|--help) sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
all=(world urdf dataset checkpoint_json checkpoint_weights latency_config latency_histogram
     joint_command served_command)
[ ${#targets[@]} -eq 0 ] && targets=("${all[@]}")
for t in "${targets[@]}"; do
  [[ " ${all[*]} " == *" $t "* ]] || { echo "fuzz.sh: unknown target '$t' (known: ${all[*]})" >&2; exit 2; }
done

# Longest input per target: a little over its largest seed.
declare -A max_len=([world]=65536 [urdf]=131072 [dataset]=131072 [checkpoint_json]=65536
                    [checkpoint_weights]=262144 [latency_config]=8192 [latency_histogram]=8192
                    [joint_command]=4096 [served_command]=4096)

build=build/fuzz
# Line tables only (-g1), as the asan configuration of scripts/build.sh: a
# finding's stack still names file and line.
cmake -S . -B "$build" -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSAIL_FUZZ=ON -DSAIL_BUILD_TESTS=OFF \
  -DSAIL_BUILD_BENCHMARKS=OFF -DSAIL_WERROR=ON \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG" >/dev/null
cmake --build "$build" -j2 --target sail_fuzzers

seeds="$build/seeds"
rm -rf "$seeds"
"$build/fuzz/sail_fuzz_seeds" "$seeds" >/dev/null

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
export LSAN_OPTIONS="suppressions=$root/fuzz/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

run_one() {
  local t=$1
  local corpus="$build/corpus/$t" findings="$build/findings/$t" log="$build/logs/$t.log"
  mkdir -p "$corpus" "$findings" "$build/logs"
  local rc=0
  "$build/fuzz/${t}_fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 \
    -malloc_limit_mb=2048 -max_len="${max_len[$t]}" -print_final_stats=1 -seed=1 \
    -artifact_prefix="$findings/" "$corpus" "$seeds/$t" >"$log" 2>&1 || rc=$?
  local runs cov
  runs=$(grep -a -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  cov=$(grep -a -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || true)
  local result=clean
  if [ $rc -ne 0 ]; then result="FINDING (exit $rc): $(ls -t "$findings" | head -1)"; fi
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$(date -u +%FT%TZ)" "$t" "$seconds" "${runs:-?}" \
    "$(ls "$corpus" | wc -l)" "${cov:-?}" "$result" >>"$build/campaigns.tsv"
  echo "fuzz.sh: $t: ${runs:-?} executions in ${seconds} s, coverage ${cov:-?}: $result"
  if [ $rc -ne 0 ]; then
    echo "---- $log (tail)"
    tail -40 "$log"
    return 1
  fi
}

failed=0
running=0
for t in "${targets[@]}"; do
  run_one "$t" &
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then
    wait -n || failed=1
    running=$((running - 1))
  fi
done
while [ "$running" -gt 0 ]; do
  wait -n || failed=1
  running=$((running - 1))
done
if [ $failed -ne 0 ]; then
  echo "fuzz.sh: findings in $build/findings/ (reproduce: $build/fuzz/<target>_fuzzer <file>)" >&2
  exit 1
fi
echo "fuzz.sh: no findings"
