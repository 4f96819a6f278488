#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for CI and for trying the
# scripts here: munged, slurmctld and slurmd as root, with a generated
# slurm.conf (proctrack/linuxproc, no cgroups, no accounting). Needs the
# Debian packages slurm-wlm and munge (`apt-get install slurm-wlm munge`).
#
#   scripts/slurm/local-cluster.sh start DIR   # writes DIR/slurm.conf, starts the daemons
#   scripts/slurm/local-cluster.sh stop DIR
#
# Then `export SLURM_CONF=DIR/slurm.conf` for sbatch, squeue and friends.
set -euo pipefail
cmd=${1:?usage: local-cluster.sh start|stop DIR}
dir=$(mkdir -p "${2:?usage: local-cluster.sh start|stop DIR}" && cd "$2" && pwd)
conf=$dir/slurm.conf
export SLURM_CONF=$conf

stop() {
    for p in slurmd slurmctld munged; do
        if [ -f "$dir/$p.pid" ]; then
            pid=$(cat "$dir/$p.pid")
            kill "$pid" 2>/dev/null || true
            # Gone, or a zombie (where nothing reaps the daemons).
            for _ in $(seq 50); do
                case $(ps -o stat= -p "$pid" 2>/dev/null) in "" | Z*) break ;; esac
                sleep 0.1
            done
            rm -f "$dir/$p.pid"
        fi
    done
}

if [ "$cmd" = stop ]; then
    stop
    exit 0
fi
[ "$cmd" = start ] || { echo "usage: local-cluster.sh start|stop DIR" >&2; exit 2; }
[ "$(id -u)" = 0 ] || { echo "local-cluster.sh: run it as root (the daemons run as root here)" >&2; exit 1; }
for b in munged slurmctld slurmd sbatch; do
    command -v "$b" > /dev/null || { echo "local-cluster.sh: $b not found; apt-get install slurm-wlm munge" >&2; exit 1; }
done

for d in slurmctld slurmd; do
    if pid=$(pgrep -x "$d"); then
        echo "local-cluster.sh: a $d is running already (pid $(echo $pid)); stop it first (local-cluster.sh stop ITS_DIR, or kill it)" >&2
        exit 1
    fi
done

# munge: a key (the package makes one; make one if it did not) and its daemon.
mkdir -p /etc/munge /run/munge /var/lib/munge /var/log/munge
[ -s /etc/munge/munge.key ] || dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 status=none
chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge
chmod 0700 /etc/munge
chmod 0400 /etc/munge/munge.key
if ! munge -n > /dev/null 2>&1; then
    runuser -u munge -- munged
    for _ in $(seq 50); do munge -n > /dev/null 2>&1 && break; sleep 0.1; done
    # Ours to stop (one that ran already is left alone).
    if [ -s /run/munge/munged.pid ]; then cp /run/munge/munged.pid "$dir/munged.pid"; else pgrep -n -x munged > "$dir/munged.pid"; fi
fi
munge -n | unmunge > /dev/null

host=$(hostname -s)
cpus=$(nproc)
mem=$(awk '/MemTotal/ { print int($2 / 1024 * 0.9) }' /proc/meminfo)
mkdir -p "$dir/state" "$dir/spool"
cat > "$conf" <<CONF
ClusterName=caustic
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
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
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=600
KillWait=5
Waittime=0
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
CONF

slurmctld -c -f "$conf"
slurmd -f "$conf"
for _ in $(seq 100); do
    if sinfo -h -o %t 2>/dev/null | grep -qE '^(idle|mix|alloc)'; then
        echo "local Slurm cluster up: $host, $cpus CPUs; export SLURM_CONF=$conf"
        exit 0
    fi
    sleep 0.2
done
echo "local-cluster.sh: the node did not come up; the logs:" >&2
tail -n 30 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
sinfo >&2 || true
exit 1
