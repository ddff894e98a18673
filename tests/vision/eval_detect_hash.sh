#!/usr/bin/env bash
# ctest case eval_detect_hash.stable_and_bad_input (tests/CMakeLists.txt): lfsim_eval_detect_hash
# prints the same hashes on the same images twice, other hashes on other images (the answers
# enter the hash), and exits 2 naming the problem for bad input (docs/errors.md).
#
#   eval_detect_hash.sh TOOL SUBSET_DIR WORK_DIR
set -uo pipefail
(($# == 3)) || { echo "usage: eval_detect_hash.sh TOOL SUBSET_DIR WORK_DIR" >&2; exit 2; }
tool=$1 subset=$2 work=$3
rm -rf "$work" && mkdir -p "$work/bad" || exit 1

hashes() { "$tool" --images 0 "$@" | awk -F'|' '/^\| (paper|refined) /{print $2 $4 $5}'; }
a=$(hashes --dir "$subset") && b=$(hashes --dir "$subset") && c=$(hashes --dir "$subset/render") || {
  echo "FAIL: the tool failed on $subset" >&2; exit 1; }
[[ $(wc -l <<<"$a") == 2 ]] || { echo "FAIL: want two rows (paper, refined), got: $a" >&2; exit 1; }
[[ $a == "$b" ]] || { echo "FAIL: two runs differ: $a / $b" >&2; exit 1; }
[[ $a != "$c" ]] || { echo "FAIL: the subset and its render half hash alike: $a" >&2; exit 1; }
echo "ok: stable: $(tr '\n' ' ' <<<"$a")"

# expect TEXT ARGS...: exit 2, TEXT on stderr, nothing on stdout
source "$(dirname "${BASH_SOURCE[0]}")/../support/expect_bad_input.sh"
printf 'not an image' >"$work/bad/000000.png"
expect "--dir: $work/missing: not a directory" --images 0 --dir "$work/missing"
expect "$work/bad/000000.png: cannot decode" --images 0 --dir "$work/bad"
expect "--bogus: unknown flag" --bogus 1
expect "--images: 'x' is not an integer" --images x
