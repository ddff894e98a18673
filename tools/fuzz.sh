#!/usr/bin/env bash
# Builds the libFuzzer targets (build-fuzz, clang-15) and runs each for a while from a copy
# of its committed corpus; docs/fuzzing.md. Prints, per target, executions per second, the
# coverage libFuzzer ends with (cov: edges, ft: features), the corpus size and whether it
# found anything. Exits 1 if any target crashed, leaked, hit UB or timed out; the input that
# did it is kept in the log folder (crash-*, leak-*, timeout-*, oom-*).
#
# Usage: tools/fuzz.sh [--seconds N] [--jobs J] [--parallel P] [--out DIR] [--no-build] [--bin DIR] [TARGET...]
#   --seconds N   run each target N seconds (default 600)
#   --jobs J      libFuzzer -jobs=J -workers=J for each target (default 1: one process)
#   --parallel P  run P targets at the same time (default 1)
#   --out DIR     logs, artifacts and the working corpora (default build-fuzz/fuzz-runs);
#                 a corpus there grows from run to run; the committed one is only read
#   --no-build    use the fuzzers already built
#   --bin DIR     run the fuzzers in DIR (default build-fuzz/tests/fuzz; implies --no-build),
#                 e.g. copies, so that build-fuzz can be rebuilt while they run
#   TARGET        scene, calibration_csv, ... (default: all of tests/fuzz/fuzz_*.cpp)
set -euo pipefail
cd "$(dirname "$0")/.."
src=$PWD

seconds=600 jobs=1 parallel=1 out=build-fuzz/fuzz-runs build=1 bin=build-fuzz/tests/fuzz targets=()
while (($#)); do
  case $1 in
    --seconds) seconds=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --parallel) parallel=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --no-build) build=0; shift ;;
    --bin) bin=$2; build=0; shift 2 ;;
    -h|--help) sed -n '2,/^set -e/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1 (--help lists them)" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
bin=$(realpath -m "$bin")
if ((${#targets[@]} == 0)); then
  for f in tests/fuzz/fuzz_*.cpp; do targets+=("$(basename "$f" .cpp | sed 's/^fuzz_//')"); done
fi

if ((build)); then
  cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-15 \
    -DLFSIM_FUZZ=ON -DLFSIM_WERROR=ON -DLFSIM_BUILD_TESTS=OFF -DLFSIM_BUILD_BENCH=OFF >/dev/null
  cmake --build build-fuzz -j2 --target lfsim_fuzz_all
fi

# The longest input worth mutating, per target: a few times the largest seed.
max_len() {
  case $1 in
    image) echo 65536 ;;
    dataset_check) echo 32768 ;;
    scene|calibration_json|operator_csv) echo 8192 ;;
    *) echo 4096 ;;
  esac
}

# Seconds one input may take before it counts as a hang: a megapixel image through three
# detectors takes seconds under the sanitizers on a loaded machine.
timeout_of() {
  case $1 in
    image|dataset_check) echo 30 ;;
    *) echo 10 ;;
  esac
}

run_one() {
  local t=$1 dir
  dir=$(realpath -m "$out/$t")
  mkdir -p "$dir/corpus"
  cp -n "$src/tests/fuzz/corpus/$t/"* "$dir/corpus/" 2>/dev/null || true
  rm -f "$dir"/fuzz-*.log "$dir/$t.log"
  local args=(-max_total_time="$seconds" -max_len="$(max_len "$t")" -timeout="$(timeout_of "$t")" -rss_limit_mb=2048
              -print_final_stats=1 -artifact_prefix="$dir/")
  [[ $t == scene ]] && args+=(-dict="$src/tests/fuzz/yaml.dict")
  ((jobs > 1)) && args+=(-jobs="$jobs" -workers="$jobs")
  local rc=0
  (cd "$dir" && ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:intercept_tls_get_addr=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$bin/fuzz_$t" "${args[@]}" corpus >"$t.log" 2>&1) || rc=$?
  ((jobs > 1)) && cat "$dir"/fuzz-*.log >>"$dir/$t.log" 2>/dev/null
  echo "$rc" >"$dir/rc"
}

summary() {
  local t=$1 dir=$out/$1 log rc done_line cov ft eps corpus found
  log=$dir/$t.log
  rc=$(cat "$dir/rc")
  # The last status line, "#N DONE cov: C ft: F corp: K/..." (or the last "pulse"/"NEW" one).
  done_line=$(grep -E '^#[0-9]+' "$log" | tail -n 1 || true)
  cov=$(sed -nE 's/.* cov: ([0-9]+).*/\1/p' <<<"$done_line")
  ft=$(sed -nE 's/.* ft: ([0-9]+).*/\1/p' <<<"$done_line")
  eps=$(grep -h 'stat::average_exec_per_sec' "$log" | awk '{ s += $2 } END { print s + 0 }')
  corpus=$(find "$dir/corpus" -type f | wc -l)
  found=$(find "$dir" -maxdepth 1 -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) -newer "$dir/rc.start" | tr '\n' ' ')
  if [[ $rc != 0 && -z $found ]]; then found="exit $rc, see $log"; fi
  printf '%-18s %8s %8s %8s %8s  %s\n' "$t" "${eps:-?}" "${cov:-?}" "${ft:-?}" "$corpus" "${found:-nothing}"
  [[ $rc == 0 && -z $found ]]
}

echo "fuzz.sh: ${#targets[@]} targets, ${seconds} s each, $parallel at a time, logs in $out" >&2
running=0
for t in "${targets[@]}"; do
  [[ -x $bin/fuzz_$t ]] || { echo "fuzz.sh: no fuzzer $bin/fuzz_$t" >&2; exit 2; }
  mkdir -p "$out/$t" && touch "$out/$t/rc.start"
  run_one "$t" &
  if ((++running >= parallel)); then wait -n || true; ((running--)); fi
done
wait

status=0
printf '%-18s %8s %8s %8s %8s  %s\n' target exec/s cov ft corpus found
for t in "${targets[@]}"; do summary "$t" || status=1; done
exit $status
