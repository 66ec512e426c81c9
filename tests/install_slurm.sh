#!/usr/bin/env bash
# Installs what tests/slurm_cluster.py needs: Debian's SLURM (slurmctld, slurmd, client
# commands) and munge. Idempotent and quiet: does nothing when every binary is present.
# Called by `make slurm-deps`. Needs root (CI and the dev machines run as root).
set -euo pipefail

need=(munged munge slurmctld slurmd slurmstepd sinfo squeue sbatch srun scontrol scancel)
missing=()
for b in "${need[@]}"; do
  command -v "$b" >/dev/null 2>&1 || missing+=("$b")
done
[ ${#missing[@]} -eq 0 ] && exit 0

if [ "$(id -u)" -ne 0 ]; then
  echo "install_slurm.sh: missing ${missing[*]}; run as root to apt-get install slurm-wlm munge" >&2
  exit 1
fi

echo "installing Debian packages slurm-wlm munge (missing: ${missing[*]})"
# Keep the packages' init scripts from starting system daemons (munge, slurmctld, slurmd)
# during install: the harness starts its own, and no systemd is running here anyway.
policy=/usr/sbin/policy-rc.d
own_policy=0
if [ ! -e "$policy" ]; then
  printf '#!/bin/sh\nexit 101\n' >"$policy"
  chmod 755 "$policy"
  own_policy=1
fi
cleanup() { if [ "$own_policy" -eq 1 ]; then rm -f "$policy"; fi; }
trap cleanup EXIT

export DEBIAN_FRONTEND=noninteractive
log=$(mktemp)
if ! { timeout 600 apt-get update -qq &&
  timeout 900 apt-get install -y -qq --no-install-recommends slurm-wlm munge; } >"$log" 2>&1; then
  cat "$log" >&2
  rm -f "$log"
  echo "install_slurm.sh: apt-get failed" >&2
  exit 1
fi
rm -f "$log"

for b in "${need[@]}"; do
  command -v "$b" >/dev/null 2>&1 || { echo "install_slurm.sh: $b still missing" >&2; exit 1; }
done
