#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for the `slurm` tests and for trying
# `lfsim ... --slurm` by hand (docs/scaling.md). No systemd: the daemons are started and
# stopped here, by the pids in their pid files, never by name.
#
#   tools/slurm/cluster.sh start DIR    munged, slurmctld, slurmd; waits until the node is idle
#   tools/slurm/cluster.sh stop DIR     stops what `start DIR` started
#   tools/slurm/cluster.sh status DIR   exit 0 when the node answers, 1 otherwise
#   tools/slurm/cluster.sh env DIR      prints `export SLURM_CONF=DIR/slurm.conf`
#
# Everything Slurm writes (slurm.conf, state, spool, logs, pid files) lies under DIR; the
# client commands (sbatch, squeue, sinfo) find the cluster through SLURM_CONF=DIR/slurm.conf.
# munged keeps its socket and pid file in /run/munge, where the clients' auth/munge looks;
# a munged already running there is used and left running.
#
# Exit codes: 0 done, 1 the cluster did not start or stop, 2 bad usage, 3 Slurm cannot run
# here (not root, packages missing: setup.sh installs them), so that tests can skip.
set -euo pipefail
shopt -s extglob

readonly kIdleTimeoutS=30   # s: slurmctld + slurmd reach `idle` in ~2 s on an idle machine
readonly kStopTimeoutS=15   # s: a daemon that outlives SIGTERM this long gets SIGKILL
readonly kMungeDir=/run/munge

die() { echo "cluster.sh: $*" >&2; exit 1; }
usage() { echo "usage: cluster.sh start|stop|status|env DIR" >&2; exit 2; }

(($# == 2)) || usage
cmd=$1
case $cmd in start | stop | status | env) ;; *) usage ;; esac
mkdir -p -- "$2"
dir=$(cd -- "$2" && pwd -P)
conf=$dir/slurm.conf
export SLURM_CONF=$conf

can_run() {
  local missing=()
  for exe in munged munge slurmctld slurmd sinfo sbatch squeue; do
    command -v "$exe" >/dev/null || missing+=("$exe")
  done
  if ((${#missing[@]})); then
    echo "cluster.sh: Slurm cannot run here: ${missing[*]} not installed (setup.sh installs slurm-wlm and munge)" >&2
    exit 3
  fi
  [[ $(id -u) -eq 0 ]] || { echo "cluster.sh: Slurm cannot run here: slurmd and munged need root (uid $(id -u))" >&2; exit 3; }
  [[ -r /etc/munge/munge.key ]] || { echo "cluster.sh: Slurm cannot run here: no /etc/munge/munge.key" >&2; exit 3; }
}

# The pid in FILE when that process is alive, else nothing (a stale file is removed).
live_pid() {
  local file=$1 pid
  [[ -f $file ]] || return 0
  pid=$(tr -dc 0-9 <"$file" 2>/dev/null || true)  # (its daemon may delete it meanwhile)
  # A zombie (dead, not yet reaped by an init that is slow to) counts as gone.
  if [[ -n $pid ]] && kill -0 "$pid" 2>/dev/null && [[ $(awk '{print $3}' "/proc/$pid/stat" 2>/dev/null) != Z ]]; then
    echo "$pid"
  else
    rm -f -- "$file"
  fi
}

munge_works() { munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; }

write_conf() {
  local node ports
  node=$(slurmd -C | head -1)
  # Ports from DIR, so that clusters of two build trees on one machine do not meet (the
  # defaults 6817/6818 are left to a real installation).
  ports=$((20000 + 2 * ($(cksum <<<"$dir" | cut -d' ' -f1) % 4000)))
  [[ $node == NodeName=* ]] || die "slurmd -C printed no node line: $node"
  # Written beside and renamed: a daemon never reads half a file.
  cat >"$conf.tmp" <<EOF
# Written by tools/slurm/cluster.sh: a single-node cluster, everything under $dir.
ClusterName=lfsim
SlurmctldHost=$(hostname -s)
SlurmctldPort=$ports
SlurmdPort=$((ports + 1))
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
SchedulerParameters=batch_sched_delay=0
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
$node State=UNKNOWN
PartitionName=lfsim Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
  mv -f -- "$conf.tmp" "$conf"
}

node_state() { timeout 5 sinfo -h -o %t 2>/dev/null | head -1 || true; }

start() {
  can_run
  local ctld node
  ctld=$(live_pid "$dir/slurmctld.pid") node=$(live_pid "$dir/slurmd.pid")
  if [[ -n $ctld && -n $node ]] && [[ $(node_state) == @(idle|mix|alloc)* ]]; then
    echo "cluster.sh: already running in $dir"
    return 0
  fi
  # Half a cluster (a daemon died, or a stale pid file): stopped, then started afresh.
  [[ -z $ctld && -z $node ]] || stop
  install -d -m 0755 "$dir/state" "$dir/spool" "$dir/log"

  install -d -o munge -g munge -m 0755 "$kMungeDir"
  if munge_works; then
    rm -f -- "$dir/munged.started"  # someone else's munged: used, not stopped by us
  else
    [[ -z $(live_pid "$kMungeDir/munged.pid") ]] || die "munged (pid $(cat "$kMungeDir/munged.pid")) runs but does not answer"
    rm -f -- "$kMungeDir/munge.socket.2" "$kMungeDir/munge.socket.2.lock"
    install -d -o munge -g munge -m 0700 "$dir/munge"
    # As root munged refuses to start ("Logfile is insecure"); it runs as its own user.
    runuser -u munge -- munged --log-file="$dir/munge/munged.log" --pid-file="$kMungeDir/munged.pid" ||
      die "munged did not start (log: $dir/munge/munged.log)"
    touch "$dir/munged.started"
    for _ in $(seq 50); do munge_works && break; sleep 0.1; done
    munge_works || die "munged started but does not answer (log: $dir/munge/munged.log)"
  fi

  write_conf
  slurmctld -f "$conf" || die "slurmctld did not start (log: $dir/log/slurmctld.log)"
  slurmd -f "$conf" || die "slurmd did not start (log: $dir/log/slurmd.log)"
  local state=""
  for ((i = 0; i < kIdleTimeoutS * 5; ++i)); do
    state=$(node_state)
    [[ $state == idle* ]] && { echo "cluster.sh: node $(hostname -s) idle; export SLURM_CONF=$conf"; return 0; }
    sleep 0.2
  done
  die "the node is not idle after ${kIdleTimeoutS} s (sinfo: '${state:-no answer}'; logs: $dir/log/)"
}

# Stops the process in pid FILE: SIGTERM, then SIGKILL after kStopTimeoutS.
stop_pid() {
  local name=$1 file=$2 pid
  pid=$(live_pid "$file")
  [[ -n $pid ]] || return 0
  kill -TERM "$pid" 2>/dev/null || true
  for ((i = 0; i < kStopTimeoutS * 10; ++i)); do
    [[ -n $(live_pid "$file") ]] || return 0
    sleep 0.1
  done
  echo "cluster.sh: $name (pid $pid) outlived SIGTERM by ${kStopTimeoutS} s; SIGKILL" >&2
  kill -KILL "$pid" 2>/dev/null || true
  rm -f -- "$file"
}

stop() {
  stop_pid slurmd "$dir/slurmd.pid"
  stop_pid slurmctld "$dir/slurmctld.pid"
  if [[ -f $dir/munged.started ]]; then
    stop_pid munged "$kMungeDir/munged.pid"
    rm -f -- "$dir/munged.started"
  fi
  echo "cluster.sh: stopped $dir"
}

case $cmd in
  start) start ;;
  stop) stop ;;
  status)
    ctld=$(live_pid "$dir/slurmctld.pid") node=$(live_pid "$dir/slurmd.pid") state=$(node_state)
    echo "cluster.sh: $dir: slurmctld ${ctld:-not running}, slurmd ${node:-not running}, node '${state:-no answer}'"
    [[ -n $ctld && -n $node && $state == @(idle|mix|alloc)* ]] ;;
  env) echo "export SLURM_CONF=$conf" ;;
esac
