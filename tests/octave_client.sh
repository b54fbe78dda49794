#!/usr/bin/env bash
# The Octave client of `--format mat`: runs simulate, freq (with its state-space JSON),
# identify, iterate, tune and bench with --format mat in a temporary folder, then
# tests/octave/check_outputs.m loads each .mat and JSON and holds them to the CSVs.
# Skipped (77), saying so, where octave-cli or octave-control is missing.
# Usage: octave_client.sh SHAKEARRAY_BIN SOURCE_DIR
set -euo pipefail
bin=$(realpath "$1")
src=$(realpath "$2")
skip() { echo "octave_client: $* (scripts/install-deps.sh installs octave and octave-control): skipped"; exit 77; }
command -v octave-cli >/dev/null || skip "octave-cli not installed"
octave-cli --no-gui --eval 'pkg load control' >/dev/null 2>&1 || skip "octave-control not installed"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"
cat > id.toml <<'TOML'
[identify]
data = "lab/mts_daq_chirp_synthetic.txt"
kind = "transfer"
input = "xc"
outputs = ["x"]
band_hz = [0.5, 20.0]
poles = 1
[identify.channels.xc]
column = "CHANNEL2"
role = "reference"
unit = "mm"
scale = 10.0
[identify.channels.x]
column = "CHANNEL0"
role = "displacement"
unit = "mm"
scale = 10.0
TOML
run() { "$bin" "$@" --no-plots --format mat >"$dir/log" 2>&1 || { cat "$dir/log"; echo "octave_client: shakearray $1 failed"; exit 1; }; }
run simulate --set simulate.time_scale=0.25 --out sim
run freq --export-state-space ss.json --out fr
run identify --config id.toml --out id
run iterate --set 'iterate.online=""' --set simulate.time_scale=0.25 --out it
run tune --set tune.max_evaluations=8 --out tu
run bench --suite "$src/tests/data/suite_tiny.toml" --jobs 2 --out be
# Octave 7 prints "ignoring const execution_exception& while preparing to exit" at every
# exit, a failed one or not: the exit code is the verdict.
octave-cli --no-gui --norc "$src/tests/octave/check_outputs.m" "$dir" 2>&1 | grep -v 'execution_exception& while preparing to exit'
exit "${PIPESTATUS[0]}"
