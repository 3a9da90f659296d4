#!/usr/bin/env bash
# A real single-node Slurm on this machine, for the `--scheduler slurm` tests
# (cli/tests/slurm_sweep.rs) and for trying job arrays by hand: munged,
# slurmctld -D and slurmd -D in the background, no systemd, its config,
# state, spool and logs under one folder. Needs root and Debian's slurm-wlm and
# munge (scripts/test installs them as root).
#
#   SLURM_CONF=$(scripts/slurm.sh up)   # prints the slurm.conf to export
#   export SLURM_CONF                   # sbatch, squeue, … read it
#   scripts/slurm.sh down
#
# The node is this host with its CPUs and memory, one partition `debug`,
# ProctrackType=proctrack/pgid and TaskPlugin=task/none (no cgroups), and no
# accounting database: finished jobs are asked of slurmctld (`scontrol`),
# which keeps them for MinJobAge.
set -euo pipefail
DIR=${GRANHOP_SLURM_DIR:-/tmp/granhop-slurm}
CONF=$DIR/slurm.conf

stop_pidfile() {
  local file=$1
  [ -f "$file" ] || return 0
  local pid
  pid=$(cat "$file")
  kill "$pid" 2>/dev/null || true
  for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  kill -9 "$pid" 2>/dev/null || true
  rm -f "$file"
}

case "${1:-}" in
up)
  "$0" down 2>/dev/null || true
  for tool in munged slurmctld slurmd sbatch; do
    command -v "$tool" >/dev/null || {
      echo "$0: $tool not found (apt-get install slurm-wlm munge)" >&2
      exit 1
    }
  done
  mkdir -p "$DIR/state" "$DIR/spool" "$DIR/munge"
  chown munge:munge "$DIR/munge"
  chmod 755 "$DIR/munge"
  [ -s /etc/munge/munge.key ] || {
    dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
    chown munge:munge /etc/munge/munge.key
    chmod 400 /etc/munge/munge.key
  }
  runuser -u munge -- munged --socket="$DIR/munge/munge.socket" \
    --pid-file="$DIR/munge/munged.pid" --log-file="$DIR/munge/munged.log" \
    --seed-file="$DIR/munge/munged.seed"
  host=$(hostname -s)
  cpus=$(nproc)
  memory_mb=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512 ))
  cat >"$CONF" <<EOF
ClusterName=granhop
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$DIR/munge/munge.socket
CredType=cred/munge
SlurmctldPort=16817
SlurmdPort=16818
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/slurmctld.log
SlurmdLogFile=$DIR/slurmd.log
ProctrackType=proctrack/pgid
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MinJobAge=3600
SchedulerParameters=sched_interval=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory_mb State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF=$CONF
  slurmctld -D -f "$CONF" >"$DIR/slurmctld.out" 2>&1 &
  slurmd -D -f "$CONF" >"$DIR/slurmd.out" 2>&1 &
  # Up when the node takes jobs.
  for _ in $(seq 100); do
    if sinfo --noheader --format=%T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
      echo "$CONF"
      exit 0
    fi
    sleep 0.2
  done
  echo "$0: Slurm did not come up in 20 s; the end of its logs:" >&2
  tail -5 "$DIR/slurmctld.log" "$DIR/slurmd.log" >&2 2>/dev/null || true
  "$0" down
  exit 1
  ;;
down)
  if [ -f "$CONF" ]; then
    SLURM_CONF=$CONF scancel --user=root --quiet 2>/dev/null || true
  fi
  stop_pidfile "$DIR/slurmd.pid"
  stop_pidfile "$DIR/slurmctld.pid"
  stop_pidfile "$DIR/munge/munged.pid"
  rm -rf "$DIR"
  ;;
*)
  echo "usage: $0 up|down" >&2
  exit 2
  ;;
esac
