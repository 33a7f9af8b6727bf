#!/usr/bin/env bash
# Wall time per evaluation episode by transport: sail eval of Lift DP at N1
# and N2 scenarios in process, over DDS with the servers polling 100 us or
# sleeping at once, and over shared memory (a RouDi from scripts/shm.sh),
# the modes alternated in each round. An episode's cost is the slope
# between the two N; every mode must write the same records (compared at
# the end). Run it on an idle machine.
# usage: bench/eval_transport_bench.sh [build dir] [rounds] [N1] [N2] [workers] [out dir]
set -euo pipefail
cd "$(dirname "$0")/.."
sail=${1:-build/release}/cli/sail
rounds=${2:-2}
n1=${3:-4}
n2=${4:-16}
workers=${5:-2}
out=${6:-/tmp/sail_eval_transport_bench}
scripts/shm.sh start >/dev/null
trap 'scripts/shm.sh stop >/dev/null || true' EXIT
modes=("process" "dds --server-spin-wait-us 100" "dds --server-spin-wait-us 0"
       "dds --shm --server-spin-wait-us 0")
printf "%-5s %-36s %8s %8s %12s\n" round mode "N1 [s]" "N2 [s]" "episode [s]"
for r in $(seq 1 "$rounds"); do
  for mode in "${modes[@]}"; do
    times=()
    for n in "$n1" "$n2"; do
      dir=$out/r${r}_n${n}_$(echo "$mode" | tr -d ' -')
      rm -rf "$dir"
      start=$(date +%s.%N)
      # shellcheck disable=SC2086  # the mode is options
      $sail eval --tasks lift --methods dp --scenarios "$n" --trials 1 --workers "$workers" \
        --no-video --transport $mode --out "$dir" >"$dir.log" 2>&1
      times+=("$(echo "$(date +%s.%N) - $start" | bc)")
    done
    slope=$(echo "scale=3; (${times[1]} - ${times[0]}) / ($n2 - $n1)" | bc)
    printf "%-5s %-36s %8.2f %8.2f %12s\n" "$r" "$mode" "${times[0]}" "${times[1]}" "$slope"
  done
done
echo "records of the $n2-scenario runs (sorted, md5):"
for dir in "$out"/r*_n"${n2}"_*; do
  [ -d "$dir" ] && echo "  $(sort "$dir/results.jsonl" | md5sum | cut -c1-12) $(basename "$dir")"
done
