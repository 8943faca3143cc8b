#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for the sweep's Slurm test. Run as root.
#   scripts/slurm-local.sh start STATE_DIR   install slurm-wlm and munge if missing, start munged,
#                                            slurmctld and slurmd; their PIDs go to STATE_DIR/pids
#   scripts/slurm-local.sh stop STATE_DIR    stop exactly the daemons `start` started
set -euo pipefail
cmd=${1:?usage: slurm-local.sh start|stop STATE_DIR}
state=${2:?usage: slurm-local.sh start|stop STATE_DIR}
mkdir -p "$state"

start() {
  if [ "$(id -u)" != 0 ]; then echo "slurm-local.sh: must run as root" >&2; exit 1; fi
  if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y --no-install-recommends slurm-wlm munge >"$state/apt.log" 2>&1 ||
      { apt-get update >>"$state/apt.log" 2>&1 && apt-get install -y --no-install-recommends slurm-wlm munge >>"$state/apt.log" 2>&1; }
  fi
  : >"$state/pids"
  if [ ! -s /etc/munge/munge.key ]; then
    mkdir -p /etc/munge
    head -c 1024 /dev/urandom >/etc/munge/munge.key
    chown munge:munge /etc/munge/munge.key
    chmod 400 /etc/munge/munge.key
  fi
  if ! pgrep -x munged >/dev/null; then
    mkdir -p /run/munge /var/lib/munge /var/log/munge
    chown munge:munge /run/munge /var/lib/munge /var/log/munge
    su -s /bin/sh munge -c /usr/sbin/munged
    sleep 0.5
    for pid in $(pgrep -x munged); do echo "munged $pid" >>"$state/pids"; done
  fi
  munge -n | unmunge >/dev/null
  local host cpus
  host=$(hostname -s)
  cpus=$(nproc)
  mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
  cat >/etc/slurm/slurm.conf <<CONF
ClusterName=local
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  slurmctld
  slurmd
  sleep 1
  echo "slurmctld $(cat /run/slurmctld.pid)" >>"$state/pids"
  echo "slurmd $(cat /run/slurmd.pid)" >>"$state/pids"
  for _ in $(seq 1 60); do
    if sinfo -h -o %T 2>/dev/null | grep -qx idle; then exit 0; fi
    sleep 0.5
  done
  echo "slurm-local.sh: the node did not become idle (see /var/log/slurm/)" >&2
  exit 1
}

stop() {
  [ -f "$state/pids" ] || exit 0
  # the last started first: slurmd, slurmctld, then munged
  tac "$state/pids" | while read -r name pid; do
    if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
      kill "$pid"
      for _ in $(seq 1 40); do kill -0 "$pid" 2>/dev/null || break; sleep 0.25; done
    fi
    echo "stopped $name $pid"
  done
  rm -f "$state/pids"
}

case "$cmd" in
  start) start ;;
  stop) stop ;;
  *) echo "usage: slurm-local.sh start|stop STATE_DIR" >&2; exit 2 ;;
esac
