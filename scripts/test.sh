#!/usr/bin/env bash
# The README's test command: installs dependencies, checks formatting, builds
# the release and the AddressSanitizer+UBSan configurations with warnings as
# errors, runs the test suite in both, then builds the libFuzzer targets and
# fuzzes each for a bounded time (scripts/fuzz.sh; any finding fails).
# SAIL_TEST_CONFIGS limits the configurations (default "release asan fuzz");
# SAIL_FUZZ_SECONDS sets the time per fuzz target (default 20).
# The sanitizer run leaves out the tests labelled slurm and netns: they start
# a Slurm cluster or network namespaces around whole `sail` evaluations and
# trainings (minutes each when instrumented); the release run has them, and
# the eval runner and worker code they drive is under the sanitizers in the
# EvalRunner and EvalRemote tests. SAIL_ASAN_ALL=1 runs everything there too.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/check-format.sh
# intercept_tls_get_addr=0: GCC 12's sanitizer runtime takes a dynamic TLS
# block that happens to start 16 bytes past a page boundary for a pre-2.25
# glibc header and reads past it, and LeakSanitizer's tracer then dies at
# exit ("Tracer caught signal 11") in a test that passed, at random. Our code
# is linked statically; only dlopen'd libraries (Mesa's driver, Cyclone's
# security plugins) have dynamic TLS, which the leak check then does not scan.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:intercept_tls_get_addr=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
for config in ${SAIL_TEST_CONFIGS:-release asan fuzz}; do
  start=$(date +%s)
  if [ "$config" = fuzz ]; then
    scripts/fuzz.sh --seconds "${SAIL_FUZZ_SECONDS:-20}"
    echo "test.sh: fuzzed in $(( $(date +%s) - start )) s"
    continue
  fi
  scripts/build.sh "$config"
  echo "test.sh: built $config in $(( $(date +%s) - start )) s"
  start=$(date +%s)
  exclude=()
  if [ "$config" = asan ] && [ "${SAIL_ASAN_ALL:-0}" != 1 ]; then
    exclude=(-LE 'slurm|netns')
    echo "test.sh: asan leaves out the slurm and netns tests (the release run has them)"
  fi
  ctest --test-dir "build/$config" -j2 --output-on-failure --timeout 600 "${exclude[@]}"
  echo "test.sh: tested $config in $(( $(date +%s) - start )) s"
done
