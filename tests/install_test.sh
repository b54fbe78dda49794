#!/usr/bin/env bash
# The package as a user gets it: `cmake --install` into a temporary prefix, examples/
# built against it with find_package(ShakeArray), then run; the installed tool run from
# its prefix; and no source or build path compiled into what was installed.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR. Writes only in its own temporary folder.
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/shakearray-install-test.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
prefix="$tmp/prefix"
cmake --install "$build" --prefix "$prefix" >/dev/null
for f in include/shakearray/version.hpp include/shakearray/core/compensator.hpp include/shakearray/iterate/drive_iteration.hpp \
         lib/cmake/ShakeArray/ShakeArrayConfig.cmake \
         share/shakearray/datasets/SOURCES.md share/shakearray/tools/bode.py bin/shakearray; do
  [ -e "$prefix/$f" ] || { echo "install_test: $f was not installed"; exit 1; }
done
# No absolute source or build path in the installed binaries and libraries.
for f in "$prefix"/lib/*.a "$prefix"/bin/shakearray; do
  if strings "$f" | grep -q -e "$src" -e "$build"; then
    echo "install_test: $f holds a source or build path:"; strings "$f" | grep -e "$src" -e "$build" | head -3; exit 1
  fi
done
cmake -S "$src/examples" -B "$tmp/examples" -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$tmp/examples" -j2 >/dev/null
# A program of one's own finds the shipped data where the prefix holds it.
SHAKEARRAY_DATA_DIR="$prefix/share/shakearray" "$tmp/examples/example_01_own_compensator" | tail -1
SHAKEARRAY_DATA_DIR="$prefix/share/shakearray" "$tmp/examples/example_02_drive_iteration" | tail -1
SHAKEARRAY_DATA_DIR="$prefix/share/shakearray" "$tmp/examples/example_03_tune" | tail -1
# The installed tool finds its data beside itself (bin/../share/shakearray).
(cd "$tmp" && "$prefix/bin/shakearray" simulate --no-plots --set simulate.pad_s=0.5 --out "$tmp/run" | tail -1)
[ -s "$tmp/run/metrics.json" ] || { echo "install_test: the installed tool wrote no metrics.json"; exit 1; }
echo "install_test: ok"
