#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for trying and testing distributed
# builds: munged, slurmctld and slurmd on localhost (Debian's slurm-wlm and
# munge, installed by deps/install.sh). Needs root.
#
#   scripts/local-slurm.sh start    # writes /etc/slurm/slurm.conf if it is not someone else's, starts the daemons,
#                                   # waits until the node takes jobs
#   scripts/local-slurm.sh status   # the node's state; exit 0 when it takes jobs
#   scripts/local-slurm.sh stop     # stops the daemons
set -euo pipefail

conf=/etc/slurm/slurm.conf
marker="# one-node cluster of worldsmith's scripts/local-slurm.sh"
spool=/var/spool/worldsmith-slurm
log=/var/log/worldsmith-slurm

die() { echo "local-slurm: $*" >&2; exit 1; }

need() {
  [ "$(id -u)" = 0 ] || die "needs root (it starts system daemons)"
  for b in munged slurmctld slurmd sinfo; do
    command -v "$b" >/dev/null || die "$b not found: install slurm-wlm and munge (deps/install.sh)"
  done
}

ready() { sinfo -h -n localhost -o %T 2>/dev/null | grep -Eq '^(idle|mixed|allocated|completing)'; }

write_conf() {
  if [ -e "$conf" ] && ! grep -qF "$marker" "$conf"; then
    die "$conf exists and is not ours; leaving it (and this machine's cluster) alone"
  fi
  mkdir -p /etc/slurm "$spool/ctld" "$spool/d" "$log"
  local cpus mem
  cpus=$(nproc)
  mem=$(($(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 1024))
  cat >"$conf" <<EOF
$marker
ClusterName=worldsmith
SlurmctldHost=localhost
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SchedulerType=sched/backfill
# Start jobs as soon as their dependencies allow: tests wait for short jobs.
SchedulerParameters=batch_sched_delay=0,sched_min_interval=100000,bf_interval=1
ReturnToService=2
StateSaveLocation=$spool/ctld
SlurmdSpoolDir=$spool/d
SlurmctldPidFile=$spool/slurmctld.pid
SlurmdPidFile=$spool/slurmd.pid
SlurmctldLogFile=$log/slurmctld.log
SlurmdLogFile=$log/slurmd.log
MaxArraySize=100001
MinJobAge=600
NodeName=localhost CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
}

start() {
  need
  write_conf
  if [ ! -s /etc/munge/munge.key ]; then
    mkdir -p /etc/munge
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  fi
  chown munge:munge /etc/munge/munge.key 2>/dev/null || true
  chmod 400 /etc/munge/munge.key
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
  if ! pgrep -x munged >/dev/null; then
    runuser -u munge -- munged || munged --force
  fi
  pgrep -x slurmctld >/dev/null || slurmctld
  pgrep -x slurmd >/dev/null || slurmd
  for _ in $(seq 60); do
    if ready; then
      echo "local-slurm: localhost takes jobs ($(sinfo -h -o '%P %c CPUs %m MB' | head -1))"
      return 0
    fi
    # A node left down by an earlier run comes back.
    scontrol update nodename=localhost state=resume >/dev/null 2>&1 || true
    sleep 1
  done
  sinfo >&2 || true
  die "the node did not come up within 60 s; see $log"
}

stop() {
  need
  scancel --user=root >/dev/null 2>&1 || true
  for d in slurmd slurmctld munged; do pkill -x "$d" 2>/dev/null || true; done
  for _ in $(seq 20); do
    pgrep -x slurmd >/dev/null || pgrep -x slurmctld >/dev/null || pgrep -x munged >/dev/null || {
      echo "local-slurm: stopped"
      return 0
    }
    sleep 0.5
  done
  die "daemons still running after 10 s"
}

status() {
  if ready; then
    sinfo -h -n localhost -o 'localhost %T, %c CPUs, %m MB'
  else
    echo "localhost: not taking jobs"
    return 1
  fi
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) status ;;
  *) echo "usage: $0 start|stop|status" >&2; exit 2 ;;
esac
