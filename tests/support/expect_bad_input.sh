# Sourced by the ctest scripts of the eval tools (tests/CMakeLists.txt). `expect TEXT ARGS...`
# runs "$tool" ARGS and fails the calling script unless the tool exits 2 with TEXT on stderr
# and nothing on stdout (docs/errors.md). The caller sets `tool` (the program) and `work` (a
# scratch directory the function writes its `out` and `err` files into).
expect() {
  local text=$1
  shift
  "$tool" "$@" >"$work/out" 2>"$work/err"
  local rc=$?
  if [[ $rc != 2 ]] || ! grep -qF -- "$text" "$work/err" || [[ -s $work/out ]]; then
    echo "FAIL: $* exited $rc (want 2), stderr / stdout:" >&2
    cat "$work/err" "$work/out" >&2
    exit 1
  fi
  echo "ok: $* -> 2: $(head -n 1 "$work/err")"
}
