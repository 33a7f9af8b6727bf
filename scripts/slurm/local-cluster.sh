#!/usr/bin/env bash
# A one-node Slurm cluster on this machine from Debian's packages (slurm-wlm,
# munge), for trying `sail eval --slurm` and for its tests: munged,
# slurmctld and slurmd with a generated slurm.conf that declares this host
# with its real CPU count, every file (keys, sockets, spool, state, logs)
# under <dir>. Nothing system-wide is touched; the daemons run as the
# calling user (root, as CI runs).
#
#   scripts/slurm/local-cluster.sh start <dir>   # prints 'export SLURM_CONF=...'
#   scripts/slurm/local-cluster.sh stop <dir>    # stops the daemons by PID
#
# Point Slurm's commands at it with SLURM_CONF=<dir>/slurm.conf. Exit 3:
# the daemons cannot start here (missing packages, no permission), with the
# reason; anything else that fails exits 1.
set -euo pipefail

usage() { sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
[ $# -eq 2 ] || usage
action=$1
dir=$2

stop() {
  local pidfile
  for pidfile in "$dir"/slurmd.pid "$dir"/slurmctld.pid "$dir"/munged.pid; do
    [ -s "$pidfile" ] || continue
    local pid
    pid=$(cat "$pidfile")
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
    rm -f "$pidfile"
  done
}

cannot() { echo "local-cluster: cannot start a Slurm cluster here: $*" >&2; stop; exit 3; }

case "$action" in
  stop) stop; exit 0 ;;
  start) ;;
  *) usage ;;
esac

for tool in munged slurmctld slurmd sinfo; do
  command -v "$tool" >/dev/null || [ -x "/usr/sbin/$tool" ] ||
    cannot "'$tool' is not installed (scripts/install-deps.sh installs slurm-wlm and munge)"
done
PATH=$PATH:/usr/sbin
mkdir -p "$dir"/spool "$dir"/state "$dir"/munge
dir=$(realpath "$dir")
stop  # a cluster of an earlier run in the same folder

# Munge: a key of our own, its socket in <dir>.
[ -s "$dir/munge/munge.key" ] || dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
chmod 700 "$dir/munge"
chmod 400 "$dir/munge/munge.key"
munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
  --pid-file="$dir/munged.pid" --log-file="$dir/munged.log" --seed-file="$dir/munge/munge.seed" ||
  cannot "munged did not start ($(tail -n 1 "$dir/munged.log" 2>/dev/null))"

host=$(hostname -s)
cpus=$(nproc)
memory_mb=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
# Ports of our own, so a second cluster (or a system one) does not collide.
port=$((20000 + $$ % 20000))
# Addressed by loopback: the host name need not resolve.
cat > "$dir/slurm.conf" <<CONF
ClusterName=sail-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=$(id -un)
SlurmdUser=$(id -un)
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
MaxArraySize=10001
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory_mb State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$dir/slurm.conf
slurmctld -i || cannot "slurmctld did not start ($(tail -n 2 "$dir/slurmctld.log" 2>/dev/null))"
slurmd -N "$host" || cannot "slurmd did not start ($(tail -n 2 "$dir/slurmd.log" 2>/dev/null))"
# Serving once the node is idle.
for _ in $(seq 100); do
  state=$(sinfo -h -N -o '%t' 2>/dev/null | head -n 1 || true)
  [ "$state" = idle ] && { echo "export SLURM_CONF=$SLURM_CONF"; exit 0; }
  sleep 0.2
done
echo "local-cluster: node $host is '${state:-unknown}', not idle, after 20 s:" >&2
tail -n 5 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
stop
exit 1
