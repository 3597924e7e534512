#!/usr/bin/env bash
# Starts a real single-node Slurm cluster (Debian's slurm-wlm and munge) in a temporary
# directory, daemons started directly (no systemd), for tests/it/slurm.rs. Prints the
# SLURM_CONF to export. Stop it with: .ci/slurm.sh stop DIR
# The settings a one-node Slurm needs without systemd or cgroups (found by trying them here):
# a loopback controller, linuxproc tracking, no accounting, munge with a private socket.
set -euo pipefail
if [ "${1:-}" = stop ]; then
  d=$2
  for p in slurmd slurmctld munged; do [ -f "$d/$p.pid" ] && kill "$(cat "$d/$p.pid")" 2>/dev/null || true; done
  exit 0
fi
sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"
if ! command -v slurmctld >/dev/null 2>&1; then
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null 2>&1 || { $sudo apt-get update -qq >/dev/null && $sudo apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null; }
fi
d=$(mktemp -d /tmp/cqlarm-slurm.XXXXXX)
chmod 755 "$d"
mkdir -p "$d/munge" "$d/state" "$d/spool" "$d/log"
chmod 755 "$d/munge"
dd if=/dev/urandom of="$d/munge/munge.key" bs=1024 count=1 status=none
chmod 600 "$d/munge/munge.key"
munged --socket="$d/munge/munge.socket" --key-file="$d/munge/munge.key" --pid-file="$d/munged.pid" --log-file="$d/log/munged.log" --seed-file="$d/munge/seed" -f </dev/null >/dev/null 2>&1
cpus=$(nproc)
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512 ))
cat > "$d/slurm.conf" <<CONF
ClusterName=cqlarm
SlurmctldHost=localhost(127.0.0.1)
SlurmUser=root
AuthType=auth/munge
AuthInfo=socket=$d/munge/munge.socket,cred_expire=10
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
SchedulerParameters=sched_interval=1,bf_interval=1
ReturnToService=2
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/log/slurmctld.log
SlurmdLogFile=$d/log/slurmd.log
KillWait=30
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$d/slurm.conf"
slurmctld -c -f "$SLURM_CONF" </dev/null >/dev/null 2>&1
slurmd -f "$SLURM_CONF" </dev/null >/dev/null 2>&1
for _ in $(seq 1 30); do
  sinfo -h -o %T 2>/dev/null | grep -q idle && break
  sleep 1
done
sinfo -h -o %T | grep -q idle || { echo "slurm did not start; see $d/log" >&2; exit 1; }
echo "$SLURM_CONF"
