#!/usr/bin/env bash
# A real Slurm on localhost: starts munged, slurmctld and slurmd with a minimal configuration
# written here (no cgroup plugins), submits the job array of 3 shards that `oddsweep slurm`
# writes with task 1 cancelled, checks that the merge (afterany) prints the line that
# resubmits it, resubmits task 1 alone (`sbatch --array=1`) and the merge, compares the merged
# file with a single-process run (h5diff --exclude-path /provenance, and every dataset's
# values) and stops the daemons.
#   slurm_array.sh OODSWEEP_BINARY STUDY
# Exit 77 (skipped) when Slurm is not installed: `scripts/setup --slurm` installs it.
set -euo pipefail
binary=$1
study=$2
for tool in slurmctld slurmd munged sbatch squeue h5diff; do
  command -v "$tool" >/dev/null || { echo "skipped: $tool not installed (scripts/setup --slurm)"; exit 77; }
done
[[ $(id -u) -eq 0 ]] || { echo "skipped: the daemons need root"; exit 77; }

work=$(mktemp -d /tmp/oddsweep_slurm.XXXXXX)
host=$(hostname)
export SLURM_CONF=$work/slurm.conf
cleanup() {
  [[ -f $work/slurmd.pid ]] && kill "$(cat "$work/slurmd.pid")" 2>/dev/null || true
  [[ -f $work/slurmctld.pid ]] && kill "$(cat "$work/slurmctld.pid")" 2>/dev/null || true
  [[ -n ${munge_pid:-} ]] && kill "$munge_pid" 2>/dev/null || true
  sleep 1
  rm -rf "$work"
}
trap cleanup EXIT
mkdir -p "$work"/{state,spool,log,munge}
cat > "$SLURM_CONF" <<CONF
ClusterName=oddsweep-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldPort=26817
SlurmdPort=26818
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF

# munge with its own key and socket, so that a system munged is left alone
dd if=/dev/urandom bs=1 count=1024 of="$work/munge/munge.key" 2>/dev/null
chmod 400 "$work/munge/munge.key"
munged --force --key-file="$work/munge/munge.key" --socket="$work/munge/socket" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/log/munged.log" --seed-file="$work/munge/seed"
munge_pid=$(cat "$work/munge/munged.pid")
# Slurm's auth/munge finds the socket through AuthInfo
sed -i "s|^AuthType=auth/munge|AuthType=auth/munge\nAuthInfo=socket=$work/munge/socket|" "$SLURM_CONF"
slurmctld
slurmd
for _ in $(seq 1 30); do
  sinfo -h -o %t 2>/dev/null | grep -q idle && break
  sleep 1
done
sinfo -h -o %t | grep -q idle || { echo "the node did not come up"; cat "$work"/log/*.log; exit 1; }

wait_idle() {
  for _ in $(seq 1 180); do
    [[ -z $(squeue -h 2>/dev/null) ]] && return 0
    sleep 1
  done
  echo "jobs still queued after 180 s:"; squeue; cat "$work"/log/*.log; exit 1
}

"$binary" slurm "$study" --tasks 3 --cpus-per-task 1 --time 00:05:00 --dir "$work/job" \
  -o "$work/job/merged.h5" >/dev/null
array=$work/job/$(basename "$study" .yaml).array.sbatch
merge=$work/job/$(basename "$study" .yaml).merge.sbatch
[[ -f $array ]] || array=$(ls "$work"/job/*.array.sbatch)
[[ -f $merge ]] || merge=$(ls "$work"/job/*.merge.sbatch)

# The array of 3, held; task 1 cancelled before it starts, the rest released; the merge
# (afterany) then runs, finds shard 1 missing and prints the line that resubmits it.
array_id=$(sbatch --parsable --hold "$array")
array_id=${array_id%%;*}
scancel "${array_id}_1"
scontrol release "$array_id"
merge_id=$(sbatch --parsable --dependency=afterany:"$array_id" "$merge")
wait_idle
[[ ! -f $work/job/merged.h5 ]] || { echo "merged although shard 1 was cancelled"; exit 1; }
grep -q "sbatch --parsable --array=1 '$array'" "$work"/job/logs/*-merge-"${merge_id%%;*}".log || {
  echo "the merge did not print the resubmit line:"; cat "$work"/job/logs/*; exit 1; }
finished=$(stat -c %Y "$work"/job/shards/*shard-0.h5)

# Task 1 resubmitted alone, the usual way, then the merge again.
sleep 1
array_id=$(sbatch --parsable --array=1 "$array")
sbatch --parsable --dependency=afterany:"${array_id%%;*}" "$merge" >/dev/null
wait_idle
[[ -f $work/job/merged.h5 ]] || { echo "no merged file"; cat "$work"/job/logs/* "$work"/log/*.log; exit 1; }
[[ $(stat -c %Y "$work"/job/shards/*shard-0.h5) == "$finished" ]] || {
  echo "the resubmitted task rewrote shard 0"; exit 1; }
"$binary" run "$study" -o "$work/single.h5" --quiet
h5diff --exclude-path /provenance "$work/job/merged.h5" "$work/single.h5"
# h5diff's exit status alone can miss unreadable objects: compare the values as well.
for d in $(h5ls "$work/single.h5" | awk '$2 == "Dataset" {print $1}'); do
  cmp <(h5dump -d "/$d" "$work/job/merged.h5" | tail -n +3) \
      <(h5dump -d "/$d" "$work/single.h5" | tail -n +3) || { echo "/$d differs"; exit 1; }
done
echo "slurm array of 3, task 1 cancelled and resubmitted alone, merge: identical to a single-process run"
