#!/usr/bin/env bash
# A real one-node Slurm cluster on this machine, for the Slurm executor tests.
#
#   one_node_cluster.sh start DIR   start munged, slurmctld, slurmd with their
#                                   config and state inside DIR; prints
#                                   SLURM_CONF=DIR/slurm.conf when a job can run
#   one_node_cluster.sh stop DIR    stop the daemons started by `start DIR`
#
# Needs root (slurmd and slurmctld run as root, munged as user munge) and the
# Debian packages slurm-wlm and munge.  Everything, including munged's socket,
# lives in DIR, so two test sessions on one machine do not meet, and the
# machine's own Slurm or munge (if any) is left alone.
set -euo pipefail

usage() { echo "usage: $0 start|stop DIR" >&2; exit 2; }
[ $# -eq 2 ] || usage
action=$1
dir=$2

stop_daemons() {
    # Each daemon wrote its pid file in DIR; only those processes are stopped.
    for name in slurmd slurmctld munged; do
        pidfile="$dir/$name.pid"
        [ -f "$pidfile" ] || continue
        pid=$(cat "$pidfile")
        if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
            kill -TERM "$pid" 2>/dev/null || true
            for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
            kill -KILL "$pid" 2>/dev/null || true
        fi
        rm -f "$pidfile"
    done
    if [ -f "$dir/munge-dir" ]; then
        rm -rf "$(cat "$dir/munge-dir")"
        rm -f "$dir/munge-dir"
    fi
}

free_port() {
    /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

start_cluster() {
    [ "$(id -u)" = 0 ] || { echo "one_node_cluster: needs root (slurmd runs as root)" >&2; exit 3; }
    for tool in munged slurmctld slurmd sbatch squeue; do
        command -v "$tool" >/dev/null || PATH="$PATH:/usr/sbin"
        command -v "$tool" >/dev/null || {
            echo "one_node_cluster: $tool not found (install the Debian packages slurm-wlm and munge)" >&2
            exit 3; }
    done
    mkdir -p "$dir/state" "$dir/spool" "$dir/log"
    # munged's folder must be reachable by the munge user (DIR may sit in a
    # private folder, e.g. pytest's) and its socket path short (108 bytes):
    # a folder of its own under /tmp, owned by munge, not writable by others.
    munge_dir=$(mktemp -d /tmp/granular-munge.XXXXXX)
    echo "$munge_dir" > "$dir/munge-dir"
    chown munge: "$munge_dir"
    chmod 755 "$munge_dir"
    key=/etc/munge/munge.key
    if [ ! -s "$key" ]; then
        mkdir -p /etc/munge
        if command -v mungekey >/dev/null; then mungekey --create --keyfile="$key"
        else dd if=/dev/urandom bs=1 count=1024 of="$key" status=none; fi
        chown munge: "$key"
        chmod 400 "$key"
    fi
    socket="$munge_dir/munge.socket"
    runuser -u munge -- munged --socket="$socket" --key-file="$key" \
        --pid-file="$munge_dir/munged.pid" --log-file="$munge_dir/munged.log" \
        --seed-file="$munge_dir/munged.seed"
    cp "$munge_dir/munged.pid" "$dir/munged.pid"

    node=$(hostname -s)
    cat > "$dir/slurm.conf" <<CONF
ClusterName=granulartest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$(free_port)
SlurmdPort=$(free_port)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool/%n
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=1
# Small waits keep the tests short; a cluster has its own values.
SlurmctldTimeout=30
SlurmdTimeout=30
KillWait=30
MinJobAge=600
MessageTimeout=10
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$(( $(awk '/MemTotal/ {print int($2 / 1024)}' /proc/meminfo) * 9 / 10 )) State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
    export SLURM_CONF="$dir/slurm.conf"
    slurmctld -f "$SLURM_CONF"
    slurmd -f "$SLURM_CONF"
    # Ready when the node is idle (it registers within seconds).
    for _ in $(seq 120); do
        state=$(sinfo --noheader --format=%T 2>/dev/null | head -1 || true)
        case "$state" in idle*|mixed*|allocated*) echo "SLURM_CONF=$SLURM_CONF"; return 0 ;; esac
        sleep 0.5
    done
    echo "one_node_cluster: the node did not become idle within 60 s; logs in $dir/log" >&2
    tail -5 "$dir/log/slurmctld.log" "$dir/log/slurmd.log" >&2 || true
    exit 1
}

case "$action" in
    start) trap 'status=$?; [ $status -eq 0 ] || stop_daemons' EXIT; start_cluster ;;
    stop) stop_daemons ;;
    *) usage ;;
esac
