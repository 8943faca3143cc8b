#!/usr/bin/env bash
# OpenSim's own check of an `sts-lab export opensim` folder against its predicted case
# (scripts/opensim_check.py): model mass and centre of mass, and OpenSim's InverseDynamicsTool
# against torques.csv. Makes a venv with the `opensim` package (pip) on first use; as root it
# installs Debian's python3-venv if that is missing. Nothing is left running.
#   scripts/opensim-check.sh EXPORT_DIR CASE_DIR [--moment-tolerance N_M]
#   scripts/opensim-check.sh --trials EXPORT_DIR RAW_DIR   (an `export opensim --ingest` folder:
#     scripts/opensim_check_trials.py)
# The venv: $STS_LAB_OPENSIM_VENV, default target/opensim-venv in this repository.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
venv=${STS_LAB_OPENSIM_VENV:-$here/../target/opensim-venv}
# Concurrent checks share one venv: the first builds it under a lock, the others wait for it.
mkdir -p "$(dirname "$venv")"
exec 9>"$venv.lock"
flock 9
if ! "$venv/bin/python" -c "import opensim" 2>/dev/null; then
  if ! python3 -c "import ensurepip" 2>/dev/null; then
    if [ "$(id -u)" != 0 ]; then echo "opensim-check.sh: python3-venv is missing and installing it needs root" >&2; exit 1; fi
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y python3-venv >/dev/null 2>&1 ||
      { apt-get update >/dev/null 2>&1 && apt-get install -y python3-venv >/dev/null 2>&1; }
  fi
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --no-cache-dir opensim==4.6 numpy
fi
flock -u 9
exec 9>&-
check=opensim_check.py
if [ "${1:-}" = --trials ]; then check=opensim_check_trials.py; shift; fi
exec "$venv/bin/python" "$here/$check" "$@"
