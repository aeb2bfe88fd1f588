#!/usr/bin/env bash
# A real single-node Slurm cluster on this machine, from Debian's packages, for trying
# `hypotrack batch slurm` locally and for the batch Slurm test (docs/batch.md).
#   scripts/slurm-local.sh start    install packages if missing (root), start munged, slurmctld, slurmd
#   scripts/slurm-local.sh status   print SLURM_CONF=... and sinfo; exit 1 when not running
#   scripts/slurm-local.sh stop     stop the daemons this script started
# State, spool, logs and the generated slurm.conf live in $HYPOTRACK_SLURM_DIR (default
# /tmp/hypotrack-slurm). Clients need `export SLURM_CONF=$HYPOTRACK_SLURM_DIR/slurm.conf`.
# Ports are non-default ($HYPOTRACK_SLURM_PORT and the next one; default 16817) so a
# system Slurm is left alone. No systemd: slurmctld and slurmd run in the foreground (-D)
# as children of a nohup'd subshell, their pids in the state folder.
set -euo pipefail
dir="${HYPOTRACK_SLURM_DIR:-/tmp/hypotrack-slurm}"
port="${HYPOTRACK_SLURM_PORT:-16817}"
conf="$dir/slurm.conf"
export SLURM_CONF="$conf"

running() { [ -f "$dir/$1.pid" ] && kill -0 "$(cat "$dir/$1.pid")" 2>/dev/null; }

install_packages() {
  local missing=()
  for p in slurmctld slurmd slurm-client munge; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -ne 0 ]; then echo "slurm-local: need root to install ${missing[*]}" >&2; exit 1; fi
  echo "slurm-local: installing ${missing[*]}" >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
}

write_conf() {
  local host node
  host="$(hostname -s)"
  # slurmd -C reports the node as it is (CPUs, sockets, cores, memory), so the node is never
  # drained for claiming more than it has.
  node="$(slurmd -C | head -n 1)"
  mkdir -p "$dir/state" "$dir/spool"
  cat >"$conf" <<EOF
ClusterName=hypotrack-local
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.daemon.pid
SlurmdPidFile=$dir/slurmd.daemon.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
$node
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

start_daemon() {  # name command...
  local name="$1"
  shift
  running "$name" && return 0
  nohup "$@" >"$dir/$name.out" 2>&1 &
  echo $! >"$dir/$name.pid"
}

case "${1:-}" in
  start)
    install_packages
    mkdir -p "$dir"
    write_conf
    if ! pgrep -x munged >/dev/null; then
      mkdir -p /run/munge && chown munge:munge /run/munge 2>/dev/null || true
      # --force: run despite the key and socket folders' permission checks inside containers.
      if [ "$(id -u)" -eq 0 ]; then runuser -u munge -- munged --force || munged --force; else munged --force; fi
      touch "$dir/munged.ours"   # stop ends only a munged this script started
    fi
    start_daemon slurmctld slurmctld -D -f "$conf"
    for _ in $(seq 50); do scontrol ping >/dev/null 2>&1 && break; sleep 0.2; done
    start_daemon slurmd slurmd -D -f "$conf"
    for _ in $(seq 100); do
      state="$(sinfo -h -N -o %t 2>/dev/null | head -n 1)"
      case "$state" in idle*|mix*|alloc*) echo "SLURM_CONF=$conf"; exit 0 ;; esac
      sleep 0.2
    done
    echo "slurm-local: the node did not come up (state '${state:-none}'); logs in $dir" >&2
    exit 1
    ;;
  status)
    running slurmctld && running slurmd || { echo "slurm-local: not running" >&2; exit 1; }
    echo "SLURM_CONF=$conf"
    sinfo
    ;;
  stop)
    for name in slurmd slurmctld; do
      if running "$name"; then
        pid="$(cat "$dir/$name.pid")"
        kill "$pid"
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -0 "$pid" 2>/dev/null && kill -9 "$pid"
      fi
      rm -f "$dir/$name.pid"
    done
    if [ -f "$dir/munged.ours" ] && [ -f /run/munge/munged.pid ]; then
      kill "$(cat /run/munge/munged.pid)" 2>/dev/null || true
      rm -f "$dir/munged.ours"
    fi
    ;;
  *)
    echo "usage: $0 start|status|stop" >&2
    exit 2
    ;;
esac
