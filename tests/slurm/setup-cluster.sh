#!/usr/bin/env bash
# A real single-node Slurm cluster on localhost from Debian's packages (slurm-wlm 22.05, munge):
# munged, slurmctld and slurmd, all as root, no systemd and no cgroups. Idempotent: installs
# only what is missing, reuses a running cluster whose daemons answer.
#
#   sudo bash tests/slurm/setup-cluster.sh [STATE_DIR]     # default /tmp/pacflyer-slurm
#   export SLURM_CONF=STATE_DIR/slurm.conf                 # then sinfo, sbatch, squeue work
#
# `stop [STATE_DIR]` stops the slurmctld and slurmd of STATE_DIR (by their pid files).
set -euo pipefail

DIR="${SLURM_STATE_DIR:-/tmp/pacflyer-slurm}"
if [ "${1:-}" = stop ]; then
    [ -n "${2:-}" ] && DIR="$2"
    # munged stays: other clusters and tools on the machine may share it.
    for d in slurmd slurmctld; do
        if [ -f "$DIR/$d.pid" ]; then
            kill "$(cat "$DIR/$d.pid")" 2>/dev/null || true
            rm -f "$DIR/$d.pid"
        fi
    done
    exit 0
fi
[ -n "${1:-}" ] && DIR="$1"
CONF="$DIR/slurm.conf"
CPUS="${SLURM_NODE_CPUS:-2}"

if [ "$(id -u)" -ne 0 ]; then
    echo "setup-cluster.sh: needs root (it installs packages and runs the daemons as root)" >&2
    exit 2
fi

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi

# munge: a key only the munge user reads, its run directory, the daemon as that user.
mkdir -p /etc/munge /run/munge /var/lib/munge /var/log/munge
if [ ! -s /etc/munge/munge.key ]; then
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
fi
chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge
chmod 400 /etc/munge/munge.key
chmod 755 /run/munge
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    runuser -u munge -- munged
    for _ in $(seq 50); do
        munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break
        sleep 0.1
    done
fi

mkdir -p "$DIR/state" "$DIR/spool" "$DIR/log"
cat >"$CONF.new" <<EOF
ClusterName=pacflyer
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
SlurmctldPort=6817
SlurmdPort=6818
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
MinJobAge=600
NodeName=localhost CPUs=$CPUS State=UNKNOWN
PartitionName=main Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
if [ -f "$CONF" ] && cmp -s "$CONF" "$CONF.new"; then
    rm "$CONF.new"
else
    mv "$CONF.new" "$CONF"
fi
export SLURM_CONF="$CONF"

running() { [ -f "$DIR/$1.pid" ] && kill -0 "$(cat "$DIR/$1.pid")" 2>/dev/null; }
running slurmctld || slurmctld -f "$CONF"
running slurmd || slurmd -f "$CONF"

for _ in $(seq 60); do
    state="$(sinfo -h -n localhost -o %T 2>/dev/null || true)"
    case "$state" in
        idle* | mixed* | allocated*) echo "slurm: localhost $state (SLURM_CONF=$CONF)"; exit 0 ;;
    esac
    sleep 0.5
done
echo "setup-cluster.sh: the node did not come up (sinfo: '${state:-}'); logs in $DIR/log" >&2
exit 1
