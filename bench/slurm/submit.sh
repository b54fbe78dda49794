#!/bin/bash
# Submits a suite as a Slurm job array of SHARDS tasks and its merge, which runs once every
# task has succeeded: bench/slurm/submit.sh SUITE OUT SHARDS. Prints both job ids.
set -euo pipefail
[ $# -eq 3 ] || { echo "usage: $0 SUITE OUT SHARDS" >&2; exit 2; }
here=$(cd "$(dirname "$0")" && pwd)
suite=$1 out=$2 n=$3
[ "$suite" = default ] || suite=$(realpath "$suite")
case $out in /*) ;; *) out=$PWD/$out ;; esac
array=$(sbatch --parsable --array=1-"$n" "$here/run_suite.sbatch" "$suite" "$out")
merge=$(sbatch --parsable --dependency=afterok:"$array" "$here/run_suite.sbatch" --merge "$out" "$n")
echo "shards: job $array (array 1-$n); merge: job $merge -> $out"
