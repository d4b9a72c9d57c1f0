#!/usr/bin/env bash
# A real single-node Slurm cluster on this machine (Debian's slurm-wlm and munge), for
# `cargo xtask slurm-test` and for trying `fwt-sim sweep --slurm --submit` (docs/sweeps.md).
#
#   scripts/slurm-single-node.sh start    # installs the packages if needed (apt-get, as root),
#                                         # starts munged, slurmctld, slurmd; waits for the node
#   export SLURM_CONF=/tmp/fwt-slurm/slurm.conf
#   scripts/slurm-single-node.sh stop     # stops the daemons it started, by their pid files
#   scripts/slurm-single-node.sh status
#
# Needs root (no systemd here: the daemons are started directly; no cgroups: proctrack/linuxproc,
# task/none). State, spool, logs and pid files live in $FWT_SLURM_DIR (default /tmp/fwt-slurm).
set -euo pipefail

cmd=${1:-start}
dir=${FWT_SLURM_DIR:-/tmp/fwt-slurm}
conf=$dir/slurm.conf
host=$(hostname -s)

log() { echo "slurm-single-node: $*" >&2; }

install_packages() {
    if command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v munged >/dev/null \
        && command -v sbatch >/dev/null; then
        return
    fi
    log "installing slurm-wlm and munge (apt-get)"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
}

munge_ok() { munge -n 2>/dev/null | unmunge >/dev/null 2>&1; }

start_munge() {
    if munge_ok; then
        return
    fi
    for d in /etc/munge /run/munge /var/log/munge /var/lib/munge; do
        mkdir -p "$d"
        chown munge:munge "$d"
    done
    chmod 0700 /etc/munge /var/log/munge /var/lib/munge
    chmod 0755 /run/munge
    if [ ! -s /etc/munge/munge.key ]; then
        dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    fi
    chown munge:munge /etc/munge/munge.key
    chmod 0400 /etc/munge/munge.key
    runuser -u munge -- /usr/sbin/munged
    touch "$dir/munge.started-here"
    for _ in $(seq 50); do
        munge_ok && return
        sleep 0.1
    done
    log "munged does not answer (munge -n | unmunge)"
    exit 1
}

write_conf() {
    local cpus mem
    cpus=$(nproc)
    mem=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.8 }' /proc/meminfo)
    mkdir -p "$dir/state" "$dir/spool"
    cat >"$conf" <<EOF
# written by scripts/slurm-single-node.sh
ClusterName=fwt
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

alive() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

start() {
    if [ "$(id -u)" != 0 ]; then
        log "needs root (apt-get, munged, slurmd)"
        exit 1
    fi
    mkdir -p "$dir"
    install_packages
    start_munge
    write_conf
    export SLURM_CONF=$conf
    alive "$dir/slurmctld.pid" || slurmctld -f "$conf"
    alive "$dir/slurmd.pid" || slurmd -f "$conf"
    for _ in $(seq 100); do
        if sinfo -h -o '%T' 2>/dev/null | grep -qx 'idle'; then
            log "node $host idle; export SLURM_CONF=$conf"
            return
        fi
        sleep 0.2
    done
    log "the node did not become idle within 20 s:"
    sinfo >&2 || true
    tail -n 20 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
    exit 1
}

stop_pidfile() {
    local f=$1
    if alive "$f"; then
        local pid
        pid=$(cat "$f")
        kill "$pid"
        for _ in $(seq 50); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
    fi
    rm -f "$f"
}

stop() {
    stop_pidfile "$dir/slurmd.pid"
    stop_pidfile "$dir/slurmctld.pid"
    if [ -e "$dir/munge.started-here" ]; then
        stop_pidfile /run/munge/munged.pid
        rm -f "$dir/munge.started-here"
    fi
    log "stopped"
}

case "$cmd" in
start) start ;;
stop) stop ;;
status)
    export SLURM_CONF=$conf
    sinfo
    squeue
    ;;
*)
    echo "usage: $0 start|stop|status" >&2
    exit 2
    ;;
esac
