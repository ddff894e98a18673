#!/usr/bin/env bash
# ctest case eval_render_cost.runs_and_bad_input (tests/CMakeLists.txt): lfsim_eval_render_cost
# draws one frame with the pattern filter on and off and prints its timing line, and exits 2
# naming the problem for bad input, with nothing on stdout.
#
#   eval_render_cost.sh TOOL WORK_DIR
set -uo pipefail
(($# == 2)) || { echo "usage: eval_render_cost.sh TOOL WORK_DIR" >&2; exit 2; }
tool=$1 work=$2
rm -rf "$work" && mkdir -p "$work" || exit 1

for f in box none; do
  out=$("$tool" --pattern-filter "$f" --frames 1) || { echo "FAIL: --pattern-filter $f exited $?" >&2; exit 1; }
  grep -qE "^pattern_filter $f, 640x480, 1 frames, .*wall [0-9.]+ ms/frame" <<<"$out" || {
    echo "FAIL: --pattern-filter $f printed: $out" >&2; exit 1; }
  echo "ok: $out"
done

# expect TEXT ARGS...: exit 2, TEXT on stderr, nothing on stdout
source "$(dirname "${BASH_SOURCE[0]}")/../support/expect_bad_input.sh"
expect "--frames: '0' is not an integer in [1, 28]" --frames 0
expect "--frames: '29' is not an integer in [1, 28]" --frames 29
expect "--frames: 'x' is not an integer" --frames x
expect "--pattern-filter: 'blur' is not box or none" --pattern-filter blur
expect "--bogus: unknown flag" --bogus 1
expect "--frames: unknown flag or missing value" --frames
