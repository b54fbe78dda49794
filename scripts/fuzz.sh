#!/usr/bin/env bash
# Fuzzes each parser for a bounded time with libFuzzer (clang), starting from fuzz/corpus/.
#   bash scripts/fuzz.sh [SECONDS_PER_TARGET [TARGET ...]]   (default 60; record config lab_text lab_export lab_lvm lab_h5 drive suite identify)
# lab_mat (the .mat reader) runs only when named: libmatio 1.5.23 itself, on crafted files
# of a few hundred bytes that claim huge structs, takes a minute and 2.5 GB inside
# Mat_VarReadNextInfo before ShakeArray sees anything, which a timed run reports as a
# timeout (fuzz/regressions/README.md). Its corpus and crashers are replayed by the test suite.
# Builds $SHAKEARRAY_FUZZ_BUILD (default build-fuzz/; clang, -DSHAKEARRAY_FUZZ=ON, which is
# ASan and UBSan on everything and libFuzzer's coverage on the parsers) if it is not
# configured yet; CI points it at its sanitizer build, so that the fuzz targets are built
# once. New inputs libFuzzer finds go to <build>/corpus/<target>/ (fuzz/corpus/ is only
# read); a crasher is written to <build>/crash-* and the script fails: keep it in
# fuzz/regressions/<target>/.
set -euo pipefail
cd "$(dirname "$0")/.."
src=$(pwd)
seconds=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(record config lab_text lab_export lab_lvm lab_h5 drive suite identify)
build=${SHAKEARRAY_FUZZ_BUILD:-build-fuzz}
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S . -B "$build" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSHAKEARRAY_FUZZ=ON \
    -DSHAKEARRAY_BUILD_TESTS=OFF >/dev/null
fi
grep -q "SHAKEARRAY_FUZZ:BOOL=ON" "$build/CMakeCache.txt" || { echo "fuzz: $build is not a -DSHAKEARRAY_FUZZ=ON build"; exit 1; }
cmake --build "$build" -j2 --target fuzz_record fuzz_config fuzz_lab_text fuzz_lab_export fuzz_lab_lvm fuzz_lab_h5 fuzz_lab_mat fuzz_drive fuzz_suite fuzz_identify
for target in "${targets[@]}"; do
  mkdir -p "$build/corpus/$target"
  echo "fuzz: $target for $seconds s"
  rc=0
  (cd "$build" && ./fuzz/fuzz_$target -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=4096 \
     -print_final_stats=1 "corpus/$target" "$src/fuzz/corpus/$target" > "fuzz_$target.log" 2>&1) || rc=$?
  tail -8 "$build/fuzz_$target.log"
  [ "$rc" -eq 0 ] || { echo "fuzz: $target failed (exit $rc): see $build/fuzz_$target.log and $build/crash-*"; exit 1; }
done
echo "fuzz: ok"
