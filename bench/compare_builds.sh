#!/usr/bin/env bash
# Issue 33's figures for two builds of ShakeArray, one after the other on this machine, so
# that "before" and "after" share its state (bench/RESULTS.md gives them with the machine):
#
#   bash bench/compare_builds.sh BEFORE_BUILD_DIR AFTER_BUILD_DIR [OUT_DIR]
#
# Each build needs apps/shakearray and bench/shakearray_bench (cmake -DSHAKEARRAY_BUILD_BENCH=ON;
# for an earlier commit: git worktree add /tmp/before COMMIT, then a Release build there).
# It prints one line per figure and build, and compares the two default suites' results.csv
# (bench/compare_results.py). Nothing else should run meanwhile. About 8 minutes.
set -euo pipefail
before=$(cd "$1" && pwd)
after=$(cd "$2" && pwd)
out=${3:-$(mktemp -d /tmp/shakearray-compare.XXXXXX)}
mkdir -p "$out"
here=$(cd "$(dirname "$0")" && pwd)
python=${SHAKEARRAY_PYTHON:-/usr/bin/python3}

seconds() {  # wall seconds of a command, or FAILED
  local t0 t1
  t0=$(date +%s.%N)
  if ! "$@" > /dev/null 2>&1; then
    echo "FAILED"
    return
  fi
  t1=$(date +%s.%N)
  "$python" -c "print(f'{$t1 - $t0:.2f}')"
}

median_ms() {  # median wall time of 21 runs, in ms
  "$python" - "$@" <<'EOF'
import subprocess, sys, time, shutil, tempfile
ts = []
for _ in range(21):
    d = tempfile.mkdtemp()
    shutil.rmtree(d)
    t = time.perf_counter()
    subprocess.run(sys.argv[1:] + ["--out", d], check=True, capture_output=True)
    ts.append(time.perf_counter() - t)
    shutil.rmtree(d, ignore_errors=True)
ts.sort()
print(f"{1e3 * ts[len(ts) // 2]:.1f}")
EOF
}

for b in "$before" "$after"; do
  name=$([ "$b" = "$before" ] && echo before || echo after)
  sa="$b/apps/shakearray"
  bench="$b/bench/shakearray_bench"
  echo "== $name: $b"
  tick=$("$bench" "simulator tick and a 2000-point*" | grep -o "tables): [0-9.]* ns" | grep -o "[0-9.]* ns")
  echo "tick (TVC, 2 tables, El Centro): $tick"
  aic=$("$bench" "[aic]" | grep -o "mean [0-9]* ns" | head -1)
  echo "aic step: $aic"
  f2=$(median_ms "$sa" freq --no-plots --set freq.points=2)
  f2000=$(median_ms "$sa" freq --no-plots --set freq.points=2000)
  echo "freq: 2 points $f2 ms, 2000 points $f2000 ms (median of 21)"
  echo "paper with figures: $(seconds "$sa" paper --out "$out/paper_$name") s"
  echo "simulate, 64 tables, --no-plots: $(seconds "$sa" simulate --no-plots --set array.tables=64 --out "$out/sim64_$name") s"
  echo "bench --suite default --jobs 2 (figures included): $(seconds "$sa" bench --suite default --jobs 2 --out "$out/suite_$name") s"
  rm -rf "$out/sim64_$name"
done
echo "== the default suite's results, before against after:"
"$python" "$here/compare_results.py" "$out/suite_before/results.csv" "$out/suite_after/results.csv" | tail -n 4
