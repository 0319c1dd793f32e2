#!/usr/bin/env bash
# A one-node Slurm on this machine, for the Slurm tests and for trying `--backend slurm`.
#
#   bash scripts/local-slurm.sh start   # installs slurm-wlm and munge if missing, starts
#                                        # munged, slurmctld and slurmd, waits for an idle node
#   export SLURM_CONF=/tmp/cemdem-slurm/slurm.conf
#   bash scripts/local-slurm.sh stop    # stops the daemons this script started
#
# Everything (configuration, state, spool, logs, munge socket) lives in $CEMDEM_SLURM_DIR
# (default /tmp/cemdem-slurm). The node is this machine with its real core count and memory;
# no cgroups (proctrack/linuxproc, task/none) and no accounting database. Only localhost is
# used. Needs root (or sudo) for the package install and the daemons.
set -euo pipefail
dir=${CEMDEM_SLURM_DIR:-/tmp/cemdem-slurm}
cmd=${1:-start}
sudo=""
[ "$(id -u)" -eq 0 ] || sudo=sudo

stop() {
    for name in slurmd slurmctld munged; do
        pidfile=$dir/$name.pid
        if [ -f "$pidfile" ]; then
            pid=$(cat "$pidfile")
            $sudo kill "$pid" 2>/dev/null || true
            for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
            rm -f "$pidfile"
        fi
    done
}

case "$cmd" in
stop)
    stop
    exit 0
    ;;
start) ;;
*)
    echo "usage: $0 start|stop" >&2
    exit 2
    ;;
esac

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    $sudo apt-get update -q
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends \
        slurm-wlm munge
fi
stop
mkdir -p "$dir/state" "$dir/spool" "$dir/munge"
chmod 700 "$dir/munge"

# munge: a key of its own and a socket in $dir.
key=$dir/munge/munge.key
[ -f "$key" ] || { dd if=/dev/urandom of="$key" bs=1024 count=1 status=none; chmod 400 "$key"; }
socket=$dir/munge/munge.socket
$sudo munged --force --key-file="$key" --socket="$socket" --pid-file="$dir/munged.pid" \
    --log-file="$dir/munged.log" --seed-file="$dir/munge/munge.seed"

host=$(hostname -s)
cpus=$(nproc)
mem_mb=$(($(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512))
port=${CEMDEM_SLURM_PORT:-6817}
cat >"$dir/slurm.conf" <<EOF
ClusterName=cemdem-local
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
SlurmctldPort=$port
SlurmdPort=$((port + 1))
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
MinJobAge=300
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$dir/slurm.conf
$sudo slurmctld -f "$SLURM_CONF"
$sudo slurmd -f "$SLURM_CONF"
for _ in $(seq 60); do
    if sinfo -h -N -o '%t' 2>/dev/null | grep -qx idle; then
        echo "local Slurm is up: export SLURM_CONF=$SLURM_CONF"
        exit 0
    fi
    sleep 0.5
done
echo "local Slurm did not come up; logs in $dir" >&2
sinfo -N 2>&1 >&2 || true
tail -n 20 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
exit 1
