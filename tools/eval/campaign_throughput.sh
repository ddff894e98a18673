#!/bin/sh
# Runs per second of `lfsim campaign` with --jobs 1 and --jobs 2 (or JOBS...) on one spec,
# each from an empty folder, and the CPU seconds per run, which show whether parallel runs
# cost more than lone ones on a machine too busy for the wall clock to tell
# (docs/performance.md, "Campaigns"). The campaigns' results.csv must be byte-identical
# (the determinism a speed-up may not cost), else it exits 1. Needs /usr/bin/time.
#   tools/eval/campaign_throughput.sh [LFSIM [SPEC [JOBS...]]]
set -eu
lfsim=${1:-build/tools/lfsim}
spec=${2:-tools/eval/campaign-throughput.yaml}
jobs="1 2"
if [ $# -gt 2 ]; then shift 2; jobs=$*; fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
runs=$("$lfsim" campaign "$spec" --list | wc -l)
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
first=
for j in $jobs; do
  /usr/bin/time -f "%e %U %S" -o "$tmp/time" "$lfsim" campaign "$spec" --quiet --jobs "$j" --out "$tmp/j$j" >/dev/null ||
    [ $? -eq 1 ]  # runs that fail their criteria are still timed
  # the last line: when runs fail, /usr/bin/time writes "Command exited with non-zero status 1" first
  read -r wall user sys <<EOF
$(tail -n 1 "$tmp/time")
EOF
  echo "$j $runs $wall $user $sys" |
    awk '{ printf "--jobs %d: %d runs in %.1f s: %.3f runs/s, %.2f CPU s per run\n", $1, $2, $3, $2 / $3, ($4 + $5) / $2 }'
  if [ -n "$first" ] && ! cmp -s "$tmp/$first/results.csv" "$tmp/j$j/results.csv"; then
    echo "results.csv differs between $first and j$j" >&2
    exit 1
  fi
  [ -n "$first" ] || first=j$j
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
