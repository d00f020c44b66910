#!/usr/bin/env bash
# A throw-away one-node Slurm cluster on localhost, for tests/cluster:
#   .ci/slurm.sh up DIR    writes DIR/slurm.conf, starts munged, slurmctld and slurmd with all
#                          their files in DIR, waits until the node takes jobs; prints
#                          SLURM_CONF=DIR/slurm.conf on success
#   .ci/slurm.sh down DIR  stops the three daemons started by `up DIR`
# Needs root (slurmd runs jobs as their user) and Debian's slurm-wlm programs (.ci/install-slurm.sh).
# Ports are taken at random in 20000-29999 so that concurrent test runs do not collide.
set -euo pipefail
cmd=${1:?usage: slurm.sh up|down DIR}
D=$(realpath -m "${2:?usage: slurm.sh up|down DIR}")
stop() {
  for p in slurmd slurmctld munged; do
    if [ -f "$D/$p.pid" ]; then kill "$(cat "$D/$p.pid")" 2>/dev/null || true; fi
  done
  sleep 0.5
  for p in slurmd slurmctld munged; do
    if [ -f "$D/$p.pid" ]; then kill -9 "$(cat "$D/$p.pid")" 2>/dev/null || true; rm -f "$D/$p.pid"; fi
  done
}
if [ "$cmd" = down ]; then stop; exit 0; fi
[ "$cmd" = up ] || { echo "usage: slurm.sh up|down DIR" >&2; exit 2; }
[ "$(id -u)" = 0 ] || { echo "not root: slurmd must run as root" >&2; exit 3; }
for p in munged slurmctld slurmd sbatch squeue sinfo; do
  command -v "$p" >/dev/null || { echo "$p not installed (.ci/install-slurm.sh)" >&2; exit 3; }
done
mkdir -p "$D/state" "$D/spool" "$D/munge"
chmod 700 "$D/munge"
head -c 1024 /dev/urandom > "$D/munge/munge.key"
chmod 400 "$D/munge/munge.key"
munged --force --key-file="$D/munge/munge.key" --socket="$D/munge/munge.sock" --pid-file="$D/munged.pid" \
  --log-file="$D/munged.log" --seed-file="$D/munge/munge.seed" \
  || { echo "munged did not start: $(tail -3 "$D/munged.log" 2>/dev/null)" >&2; exit 4; }
H=$(hostname -s)
NCPU=$(nproc)
PORT=$((20000 + RANDOM % 5000 * 2))
cat > "$D/slurm.conf" <<CONF
ClusterName=shgrain-test
SlurmctldHost=$H(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$D/munge/munge.sock
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/slurmctld.log
SlurmdLogFile=$D/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldParameters=enable_configless
NodeName=$H NodeAddr=127.0.0.1 CPUs=$NCPU State=UNKNOWN
PartitionName=test Nodes=$H Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$D/slurm.conf"
slurmctld -f "$SLURM_CONF" -i || { stop; echo "slurmctld did not start: $(tail -5 "$D/slurmctld.log" 2>/dev/null)" >&2; exit 4; }
slurmd -f "$SLURM_CONF" || { stop; echo "slurmd did not start: $(tail -5 "$D/slurmd.log" 2>/dev/null)" >&2; exit 4; }
for _ in $(seq 1 60); do
  if sinfo -h -o '%T' 2>/dev/null | grep -qx idle; then echo "SLURM_CONF=$SLURM_CONF"; exit 0; fi
  sleep 0.5
done
echo "the node never became idle: $(sinfo 2>&1 | tail -2); $(tail -5 "$D/slurmd.log" 2>/dev/null)" >&2
stop
exit 4
