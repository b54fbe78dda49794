#!/usr/bin/env bash
# 11: MATLAB/Octave users: the runner of 11_octave_loads_results.m. It writes a run, a
# frequency response with its state space, and a small suite with --format mat into a
# temporary folder, then runs the Octave script on them. Skipped (77), saying so, where
# octave-cli or octave-control is missing. Usage: 11_octave_loads_results.sh SHAKEARRAY_BIN
set -euo pipefail
bin=$(realpath "$1")
here=$(cd "$(dirname "$0")" && pwd)
command -v octave-cli >/dev/null && octave-cli --eval 'pkg load control' >/dev/null 2>&1 ||
  { echo "example 11: octave-cli with octave-control not installed (scripts/install-deps.sh installs them): skipped"; exit 77; }
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"
"$bin" simulate --no-plots --format mat --set compensator.name='"ffc"' --out run >/dev/null
"$bin" freq --no-plots --format mat --set compensator.name='"ffc"' --out freq >/dev/null
printf '[suite]\nname = "g"\n[axes]\ncompensators = [{ label = "tvc", name = "none" }, { label = "ffc", name = "ffc" }]\ngamma_pct = [0, 5, 10, 15]\n[[study]]\nname = "gamma"\nvary = ["compensators", "gamma_pct"]\n' > g.toml
"$bin" bench --no-plots --format mat --suite g.toml --jobs 2 --out bench >/dev/null 2>&1
# Octave 7 prints "ignoring const execution_exception& while preparing to exit" at every
# exit: the exit code is the verdict.
octave-cli --no-gui --norc "$here/11_octave_loads_results.m" "$dir" 2>&1 | grep -v 'execution_exception& while preparing to exit'
exit "${PIPESTATUS[0]}"
