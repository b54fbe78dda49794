#!/bin/bash
# A benchmark suite on a Slurm cluster: one array task per shard, then a merge.
#
#   bench/slurm/submit.sh SUITE OUT SHARDS        submits both (the merge after every shard)
#
# or by hand (OUT an absolute path on a file system every node sees):
#   jid=$(sbatch --parsable --array=1-4 bench/slurm/run_suite.sbatch SUITE OUT)
#   sbatch --dependency=afterok:$jid bench/slurm/run_suite.sbatch --merge OUT 4
#
# Shard k writes OUT.shard-k/ (`shakearray bench --shard k/n`); a task that is killed or
# preempted and run again resumes its shard where it stopped. The merge joins them into
# OUT/ (`shakearray bench merge`), with the summary and figures. The tool is $SHAKEARRAY
# (default: shakearray on the PATH); each task uses the CPUs Slurm gives it.
#SBATCH --job-name=shakearray-suite
#SBATCH --cpus-per-task=2
#SBATCH --output=shakearray-suite-%A_%a.out
set -euo pipefail
tool=${SHAKEARRAY:-shakearray}
if [ "${1:-}" = "--merge" ]; then
  out=$2 n=$3
  shards=()
  for k in $(seq 1 "$n"); do shards+=("$out.shard-$k"); done
  exec "$tool" bench merge "${shards[@]}" --out "$out" ${SHAKEARRAY_BENCH_FLAGS:-}
fi
suite=$1 out=$2
k=${SLURM_ARRAY_TASK_ID:?run as an array job: sbatch --array=1-N}
n=${SLURM_ARRAY_TASK_COUNT:?run as an array job: sbatch --array=1-N}
exec "$tool" bench --suite "$suite" --out "$out.shard-$k" --shard "$k/$n" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  ${SHAKEARRAY_BENCH_FLAGS:-}
