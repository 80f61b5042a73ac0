#!/usr/bin/env bash
# Builds and runs the libFuzzer targets of tests/fuzz (docs/fuzzing.md).
#
#   scripts/fuzz.sh [--time SECONDS | --runs N] [--jobs J] [TARGET...]
#
# TARGET: record_file model_file landmark_pts landmark_asf landmark_dat landmark_json calib_yaml
# fitter (default: all). Each target runs for SECONDS (default 60) or N inputs, one after the
# other, under `nice -n 19`, with -rss_limit_mb=2048 (an input that makes a reader allocate more
# is a finding) and -timeout=10 (one input running longer is a finding: a hang).
#
# Needs clang with libFuzzer and the sanitizer runtimes; on Debian 12:
#   apt-get install -y clang libclang-rt-14-dev      (clang 14 ships libclang_rt.fuzzer-x86_64.a)
# Not part of scripts/setup.sh: the CI build (g++) does not fuzz. Override the compiler with
# CXX=clang++-15 etc. Environment: FUZZ_BUILD_JOBS (default 1), FUZZ_NO_BUILD=1, FUZZ_MAX_LEN
# (default 65536 bytes per input), FUZZ_TIMEOUT (seconds per input, default 10).
#
# Layout: build-fuzz/ (the clang build, configured with -DAAM25D_FUZZ=ON), build-fuzz/corpus/T/
# (the corpus a run grows; tests/fuzz/corpus/T/ holds the committed seeds, read only), crash,
# leak, timeout and out-of-memory inputs go to tests/fuzz/crashes/T/ (keep them: after the fix
# each one becomes a regression seed in tests/fuzz/corpus/T/ and a unit test), logs to
# build-fuzz/logs/T.log. The summary lists per target the inputs executed, the coverage
# (libFuzzer's cov: edges and ft: features), the corpus size and the findings; the exit status is
# 1 when any target found something.
set -euo pipefail
cd "$(dirname "$0")/.."

ALL_TARGETS=(record_file model_file landmark_pts landmark_asf landmark_dat landmark_json calib_yaml
  fitter)
seconds=60
runs=""
targets=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --time) seconds="$2"; runs=""; shift 2 ;;
    --runs) runs="$2"; shift 2 ;;
    -h|--help) sed -n "2,25p" "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
[[ ${#targets[@]} -eq 0 ]] && targets=("${ALL_TARGETS[@]}")
for t in "${targets[@]}"; do
  [[ " ${ALL_TARGETS[*]} " == *" $t "* ]] || { echo "fuzz.sh: unknown target '$t'" >&2; exit 2; }
done

CXX="${CXX:-clang++}"
command -v "$CXX" >/dev/null || { echo "fuzz.sh: $CXX not found (apt-get install clang libclang-rt-14-dev)" >&2; exit 2; }
BUILD=build-fuzz
if [[ ! -f $BUILD/CMakeCache.txt ]]; then
  nice -n 19 cmake -S . -B "$BUILD" -DAAM25D_FUZZ=ON -DCMAKE_CXX_COMPILER="$CXX" \
    -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-g -O1" -DAAM25D_BUILD_TESTS=OFF \
    -DAAM25D_BUILD_BENCHMARKS=OFF -DAAM25D_WITH_DLIB=OFF
fi
build_targets=()
for t in "${targets[@]}"; do build_targets+=(--target "fuzz_$t"); done
# FUZZ_NO_BUILD=1 skips the build (e.g. a second run of other targets beside a first one).
[[ -n ${FUZZ_NO_BUILD:-} ]] ||
  nice -n 19 cmake --build "$BUILD" -j "${FUZZ_BUILD_JOBS:-1}" "${build_targets[@]}"

# Temporary input files in memory where there is /dev/shm.
tmp_root=/tmp
[[ -d /dev/shm && -w /dev/shm ]] && tmp_root=/dev/shm
export TMPDIR="$(mktemp -d "$tmp_root/aam25d-fuzz.XXXXXX")"
trap 'rm -rf "$TMPDIR"' EXIT
# Leaks are findings; abort on the first UBSan report so it is kept as a crash input.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

mkdir -p "$BUILD/logs"
summary=()
status=0
for t in "${targets[@]}"; do
  work="$BUILD/corpus/$t"
  crashes="tests/fuzz/crashes/$t"
  mkdir -p "$work" "$crashes"
  limit=(-max_total_time="$seconds")
  [[ -n $runs ]] && limit=(-runs="$runs")
  log="$BUILD/logs/$t.log"
  echo "== fuzz_$t: ${runs:+$runs inputs}${runs:-$seconds s} (log $log)"
  start=$(date +%s)
  set +e
  nice -n 19 "$BUILD/fuzz/fuzz_$t" "${limit[@]}" -rss_limit_mb=2048 -timeout="${FUZZ_TIMEOUT:-10}" \
    -max_len="${FUZZ_MAX_LEN:-65536}" -print_final_stats=1 -artifact_prefix="$crashes/" \
    "$work" "tests/fuzz/corpus/$t" >"$log" 2>&1
  rc=$?
  set -e
  elapsed=$(( $(date +%s) - start ))
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1 || true)
  last=$(grep -E '^#[0-9]+' "$log" | tail -1 || true)
  cov=$(grep -o 'cov: [0-9]*' <<<"$last" | grep -o '[0-9]*' || true)
  ft=$(grep -o 'ft: [0-9]*' <<<"$last" | grep -o '[0-9]*' || true)
  corpus=$(ls "$work" | wc -l)
  findings=$(grep -cE '^==[0-9]+==ERROR|runtime error:|deadly signal|ERROR: libFuzzer' "$log" || true)
  if [[ $rc -ne 0 || $findings -ne 0 ]]; then
    status=1
    what="FINDING (rc $rc): $(grep -m1 -E 'ERROR|runtime error|deadly signal' "$log" | cut -c1-100 || true)"
  else
    what="no findings"
  fi
  summary+=("$(printf '%-14s %10s inputs %6ss  cov %5s  ft %6s  corpus %5s  %s' "$t" \
    "${execs:-?}" "$elapsed" "${cov:-?}" "${ft:-?}" "$corpus" "$what")")
done

echo
echo "== summary (inputs executed, seconds, edges covered, features, corpus files, findings)"
printf '%s\n' "${summary[@]}"
[[ $status -eq 0 ]] || echo "crash inputs: tests/fuzz/crashes/<target>/ (reproduce: $BUILD/fuzz/fuzz_<target> FILE)"
exit $status
