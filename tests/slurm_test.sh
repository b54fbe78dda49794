#!/bin/bash
# The Slurm job array of bench/slurm/run_suite.sbatch on a real one-node Slurm: starts
# munged and a slurmctld and a slurmd of its own (its own configuration, ports, key and
# spool in a temporary folder), submits the tiny suite as a two-task array and its
# merge, and compares the merged results.csv with a single-process run. Skips (exit 77,
# with the reason) where slurm-wlm or munge is not installed or the daemons do not come
# up; it then says how to run it by hand.
#   tests/slurm_test.sh BUILD_DIR SOURCE_DIR
set -uo pipefail
build=$(realpath "$1") src=$(realpath "$2")
tool=$build/apps/shakearray suite=$src/tests/data/suite_tiny.toml
skip() { echo "SKIPPED: $*"; echo "(by hand, on a machine with slurm-wlm and munge: bash tests/slurm_test.sh build .)"; exit 77; }
for b in munged slurmctld slurmd sbatch squeue sinfo; do
  command -v "$b" > /dev/null || [ -x "/usr/sbin/$b" ] || skip "$b is not installed (apt-get install slurm-wlm munge)"
done
[ "$(id -u)" = 0 ] || skip "the test starts slurmd, which must run as root here"
work=$(mktemp -d /tmp/shakearray_slurm.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null; done
  sleep 1
  for p in "${pids[@]}"; do kill -9 "$p" 2> /dev/null; done
  rm -rf "$work"
}
trap cleanup EXIT
export PATH=$PATH:/usr/sbin
mkdir -p "$work"/{munge,spool,state,out}
chmod 700 "$work/munge"
dd if=/dev/urandom of="$work/munge/key" bs=1024 count=1 2> /dev/null
chmod 400 "$work/munge/key"
sock=$work/munge/socket
munged --key-file="$work/munge/key" --socket="$sock" --pid-file="$work/munge/pid" --log-file="$work/munge/log" \
  --seed-file="$work/munge/seed" --force > /dev/null 2>&1 || skip "munged did not start: $(tail -1 "$work/munge/log" 2> /dev/null)"
pids+=("$(cat "$work/munge/pid")")
host=$(hostname -s)
port=$((20000 + RANDOM % 20000))
cat > "$work/slurm.conf" << CONF
ClusterName=shakearraytest
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
SwitchType=switch/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=2 State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf
slurmctld -D -f "$SLURM_CONF" > "$work/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" > "$work/slurmd.out" 2>&1 &
pids+=($!)
up=0
for _ in $(seq 1 60); do
  if sinfo -h -o %t 2> /dev/null | grep -qE "^idle"; then up=1; break; fi
  sleep 0.5
done
[ $up = 1 ] || skip "the one-node Slurm did not come up in 30 s: $(tail -2 "$work/slurmctld.log" "$work/slurmd.log" 2> /dev/null | tr '\n' ' ')"

# The reference: one process.
"$tool" bench --suite "$suite" --out "$work/single" --no-plots > /dev/null 2>&1 || { echo "FAILED: the single run"; exit 1; }
cd "$work/out"
export SHAKEARRAY=$tool SHAKEARRAY_BENCH_FLAGS=--no-plots
ids=$(bash "$src/bench/slurm/submit.sh" "$suite" "$work/out/merged" 2) || { echo "FAILED: submit"; exit 1; }
echo "$ids"
for _ in $(seq 1 240); do
  [ -z "$(squeue -h 2> /dev/null)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h)" ] || { echo "FAILED: jobs still queued after 120 s"; squeue; exit 1; }
if ! cmp "$work/single/results.csv" "$work/out/merged/results.csv"; then
  echo "FAILED: the merged shards differ from the single run"
  cat "$work/out"/*.out 2> /dev/null | tail -20
  exit 1
fi
for k in 1 2; do
  [ -f "$work/out/merged.shard-$k/results.csv" ] || { echo "FAILED: shard $k wrote nothing"; exit 1; }
done
echo "OK: two Slurm array tasks and their merge equal the single run ($(($(wc -l < "$work/single/results.csv") - 1)) runs)"
