#!/usr/bin/env bash
# A single-node Slurm cluster private to one test run, for the sweep's Slurm test. Run as root.
# Its configuration, munge key, sockets, spool and logs live in STATE_DIR; nothing in /etc is read
# or written, and its ports are not Slurm's defaults, so a real cluster's daemons are never met.
#   scripts/slurm-local.sh start STATE_DIR   install slurm-wlm and munge if missing (apt), start
#                                            munged, slurmctld and slurmd; their PIDs go to
#                                            STATE_DIR/pids; the clients need
#                                            SLURM_CONF=STATE_DIR/slurm.conf
#   scripts/slurm-local.sh stop STATE_DIR    stop exactly the daemons `start` started
set -euo pipefail
cmd=${1:?usage: slurm-local.sh start|stop STATE_DIR}
state=${2:?usage: slurm-local.sh start|stop STATE_DIR}
mkdir -p "$state"
state=$(cd "$state" && pwd)

start() {
  if [ "$(id -u)" != 0 ]; then echo "slurm-local.sh: must run as root" >&2; exit 1; fi
  if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y --no-install-recommends slurm-wlm munge >"$state/apt.log" 2>&1 ||
      { apt-get update >>"$state/apt.log" 2>&1 && apt-get install -y --no-install-recommends slurm-wlm munge >>"$state/apt.log" 2>&1; }
  fi
  : >"$state/pids"
  mkdir -p "$state/munge" "$state/spool/ctld" "$state/spool/d" "$state/log"
  head -c 1024 /dev/urandom >"$state/munge/munge.key"
  chmod 400 "$state/munge/munge.key"
  munged --key-file="$state/munge/munge.key" --socket="$state/munge/munge.socket" \
    --pid-file="$state/munge/munged.pid" --log-file="$state/munge/munged.log" \
    --seed-file="$state/munge/munged.seed" -f
  for _ in $(seq 1 40); do [ -s "$state/munge/munged.pid" ] && break; sleep 0.25; done
  echo "munged $(cat "$state/munge/munged.pid")" >>"$state/pids"
  local host cpus
  host=$(hostname -s)
  cpus=$(nproc)
  cat >"$state/slurm.conf" <<CONF
ClusterName=private
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
AuthInfo=socket=$state/munge/munge.socket
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
StateSaveLocation=$state/spool/ctld
SlurmdSpoolDir=$state/spool/d
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldPort=16817
SlurmdPort=16818
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF="$state/slurm.conf"
  slurmctld
  slurmd
  for d in slurmctld slurmd; do
    for _ in $(seq 1 40); do [ -s "$state/$d.pid" ] && break; sleep 0.25; done
    echo "$d $(cat "$state/$d.pid")" >>"$state/pids"
  done
  for _ in $(seq 1 60); do
    if sinfo -h -o %T 2>/dev/null | grep -qx idle; then exit 0; fi
    sleep 0.5
  done
  echo "slurm-local.sh: the node did not become idle (see $state/log/)" >&2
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
