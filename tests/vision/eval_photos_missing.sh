#!/usr/bin/env bash
# ctest case eval_detect_photos.missing_photos (tests/CMakeLists.txt): lfsim_eval_detect_photos
# without photographs. --photos folders without any are bad input (exit 2, naming them); no
# photographs installed is a missing resource (exit 1, naming the folders searched and the
# packages). The installed folders are hidden by an empty tmpfs in a private mount namespace
# where they exist (needs root; otherwise that half is skipped, exit 77).
#
#   eval_photos_missing.sh TOOL WORK_DIR
set -uo pipefail
(($# == 2)) || { echo "usage: eval_photos_missing.sh TOOL WORK_DIR" >&2; exit 2; }
tool=$1 work=$2
rm -rf "$work" && mkdir -p "$work/empty" || exit 1

expect() {  # expect CODE TEXT COMMAND...: exit status CODE and TEXT on stderr
  local code=$1 text=$2
  shift 2
  "$@" --images 1 >"$work/out" 2>"$work/err"
  local rc=$?
  if [[ $rc != "$code" ]] || ! grep -qF -- "$text" "$work/err"; then
    echo "FAIL: $* exited $rc (want $code), stderr:" >&2
    cat "$work/err" >&2
    exit 1
  fi
  [[ -s $work/out ]] && { echo "FAIL: $* wrote to stdout:" >&2; cat "$work/out" >&2; exit 1; }
  echo "ok: $* -> $rc: $(head -n 1 "$work/err")"
}

expect 2 "--photos: no photographs found under $work/empty" "$tool" --photos "$work/empty"

hidden="/usr/share/backgrounds"
if [[ ! -d $hidden ]]; then
  expect 1 "no photographs found under" "$tool"
elif unshare -m true 2>/dev/null; then
  expect 1 "(install mate-backgrounds and ukui-wallpapers: setup.sh)" \
    unshare -m sh -c 'mount -t tmpfs none "$1" && shift && exec "$@"' hide "$hidden" "$tool"
else
  echo "skipped: photographs are installed and no mount namespace to hide them (not root)"
  exit 77
fi
