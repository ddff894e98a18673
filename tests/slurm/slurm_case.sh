#!/usr/bin/env bash
# One `slurm` ctest case (tests/CMakeLists.txt): lfsim --slurm on the single-node cluster
# that the fixture test slurm.cluster_start started (tools/slurm/cluster.sh), merged, and
# compared with the local run byte for byte; then a shard's output deleted, the merge's
# report of it (shard, log path) and its one resubmit command run.
#
#   slurm_case.sh CASE LFSIM CLUSTER_DIR WORK_DIR     CASE: dataset | stress | campaign
#
# Exit 0 pass, 1 fail, 77 skipped (no cluster: the setup test said why).
set -euo pipefail
(($# == 4)) || { echo "usage: slurm_case.sh dataset|stress|campaign LFSIM CLUSTER_DIR WORK_DIR" >&2; exit 2; }
case_name=$1 lfsim=$2 cluster=$3 work=$4
here=$(cd "$(dirname "$0")" && pwd)
readonly kJobTimeoutS=90  # s: both cases' jobs finish in ~10 s on an idle 2-core machine

if ! "$here/../../tools/slurm/cluster.sh" status "$cluster" >/dev/null 2>&1; then
  echo "SKIPPED: no Slurm cluster in $cluster (slurm.cluster_start printed why: not root, or slurm-wlm/munge not installed)"
  exit 77
fi
export SLURM_CONF=$cluster/slurm.conf
fail() { echo "FAIL: $*" >&2; exit 1; }

# A directory with a space and a quote: every path in the scripts must be quoted.
root="$work/$case_name it's"
rm -rf -- "$root"
mkdir -p -- "$root"
cd -- "$root"

# Waits until the jobs IDS (comma-separated) have left the queue, then checks each COMPLETED.
wait_jobs() {
  local ids=$1
  for ((i = 0; i < kJobTimeoutS * 5; ++i)); do
    [[ -z $(squeue -h -j "$ids" 2>/dev/null) ]] && break
    sleep 0.2
  done
  [[ -z $(squeue -h -j "$ids" 2>/dev/null) ]] || { squeue; fail "jobs $ids still queued after ${kJobTimeoutS} s"; }
  for id in ${ids//,/ }; do
    state=$(scontrol show job "$id" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | sort -u | tr '\n' ' ')
    [[ $state == "JobState=COMPLETED " ]] || fail "job $id: ${state:-unknown state}"
  done
}

# Submits `lfsim ARGS... --slurm ...` and prints "ARRAY_ID,MERGE_ID".
submit() {
  local out
  out=$("$lfsim" "$@") || fail "lfsim $*: exit $?"
  local a m
  a=$(sed -n 's/^array job \([0-9]*\) .*/\1/p' <<<"$out")
  m=$(sed -n 's/^merge job \([0-9]*\) .*/\1/p' <<<"$out")
  [[ -n $a && -n $m ]] || fail "no job ids in: $out"
  echo "$a,$m"
}

same_tree() {  # LOCAL MERGED [EXCLUDE]: every file of LOCAL, byte for byte, and no other (DIR/slurm aside)
  diff -r --exclude=slurm ${3:+--exclude=$3} -- "$1" "$2" || fail "$2 differs from the local run $1"
}

# Deletes FILE, runs the merge by hand, checks that it names shard K/N with its log, then runs
# the resubmit command it printed and waits for it.
break_and_resubmit() {
  local file=$1 k=$2 n=$3 dir=$4
  shift 4
  rm -rf -- "$file"
  local err rc=0
  err=$("$@" 2>&1 >/dev/null) || rc=$?
  echo "$err"
  ((rc == 1)) || fail "merge after deleting $file: exit $rc, expected 1"
  grep -qF "shard $k/$n: " <<<"$err" || fail "merge did not name shard $k/$n"
  grep -qF "(log: $dir/slurm/logs/" <<<"$err" || fail "merge gave no log path for shard $k/$n"
  grep -qE "_$k\.out\)" <<<"$err" || fail "merge's log path is not task $k's"
  local resubmit
  resubmit=$(sed -n 's/.*resubmit only them, then the merge: //p' <<<"$err")
  [[ $resubmit == *"--array=$k "* ]] || fail "no resubmit command for only shard $k: $resubmit"
  local merge_id
  merge_id=$(eval "$resubmit" | grep -o '[0-9]*$') || fail "resubmit command failed: $resubmit"
  wait_jobs "$merge_id"
}

small=(--set camera.width=160 --set camera.height=120)
case $case_name in
  dataset)
    ids=()
    for format in folder coco webdataset; do
      "$lfsim" dataset --count 6 --jobs 1 --quiet --format "$format" --shard-samples 1 --out "local-$format" "${small[@]}"
      ids+=("$(submit dataset --count 6 --jobs 1 --quiet --format "$format" --shard-samples 1 --out "slurm $format" \
        "${small[@]}" --slurm --array-size 2)")
    done
    wait_jobs "$(IFS=,; echo "${ids[*]}")"
    for format in folder coco webdataset; do same_tree "local-$format" "slurm $format"; done
    # Shard 1 of the COCO dataset makes the odd samples.
    break_and_resubmit "$root/slurm coco/labels/000000003.json" 1 2 "$root/slurm coco" \
      "$lfsim" dataset-merge "slurm coco" --shards 2
    same_tree local-coco "slurm coco"
    ;;
  stress)
    grid=(--quick --samples 2 --negatives 1 --photo-samples 2 --detectors refined,paper --casts 1,2
      --illuminations 1 --temperatures 5500 --noises 30 --blurs 0 --jpegs 100 --distances 1 --angles 0
      --appearances white-primary --backgrounds enclosure "${small[@]}")
    "$lfsim" stress "${grid[@]}" --out local >/dev/null
    wait_jobs "$(submit stress "${grid[@]}" --out "slurm run" --slurm --array-size 3)"
    for f in results.csv transfer.csv heatmap-refined.png heatmap-paper.png; do
      cmp -- "local/$f" "slurm run/$f" || fail "$f differs from the local run"
    done
    # The wall time is the one difference: the merged run reports its shards' sum.
    cmp <(grep -v '"seconds"' local/summary.json) <(grep -v '"seconds"' "slurm run/summary.json") ||
      fail "summary.json differs from the local run (beyond seconds)"
    cmp <(sed 's/ cells, [0-9.]* s\./ cells, S s./' local/report.md) \
      <(sed 's/ cells, [0-9.]* s\./ cells, S s./' "slurm run/report.md") || fail "report.md differs from the local run"
    break_and_resubmit "$root/slurm run/shards/stress-1-of-3.json" 1 3 "$root/slurm run" \
      "$lfsim" stress-merge "slurm run" --shards 3
    cmp -- local/results.csv "slurm run/results.csv" || fail "results.csv differs after the resubmit"
    ;;
  campaign)
    # 4 runs (2 scenes x 2 seeds, 2 s each at 160x120), one per array task.
    cat >spec.yaml <<EOF
scenes: [$here/../../scenes/straight.yaml, default]
seeds: [1, 2]
duration: 2
set: {camera.width: 160, camera.height: 120}
criteria: {max_follow_range_rmse_m: 1, min_detection_rate: 0.5, max_position_rmse_m: 0.5}
EOF
    "$lfsim" campaign spec.yaml --quiet --out local >/dev/null || fail "local campaign: exit $?"
    wait_jobs "$(submit campaign spec.yaml --quiet --out "slurm run" --slurm --array-size 4)"
    # (DIR/shards: what each shard recorded of its N, for campaign-merge)
    same_tree local "slurm run" shards
    # One run's folder deleted: the merge names its shard and that task's log.
    run=$(cd "slurm run/runs" && ls | head -1)
    [[ -n $run ]] || fail "no runs in slurm run/runs"
    rm -rf -- "slurm run/runs/$run"
    k=$("$lfsim" campaign-merge "slurm run" --shards 4 2>&1 | sed -n "s|.*missing run $run (shard \([0-9]*\)/4)|\1|p" || true)
    [[ -n $k ]] || fail "campaign-merge did not name the shard of the deleted run $run"
    break_and_resubmit "$root/slurm run/runs/$run" "$k" 4 "$root/slurm run" \
      "$lfsim" campaign-merge "slurm run" --shards 4
    same_tree local "slurm run" shards
    ;;
  *) fail "unknown case $case_name" ;;
esac
echo "PASS: $case_name"
