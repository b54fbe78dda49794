#!/usr/bin/env bash
# The package as a user gets it: `cmake --install` into a temporary prefix, examples/
# built against it with find_package(ShakeArray), then run; the installed tool run from
# its prefix; and no source or build path compiled into what was installed.
# With a third argument, PYTHON (the interpreter the module was built for), the Python module
# is checked too: installed, imported from the prefix, run from elsewhere.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR [PYTHON]. Writes only in its own temporary folder.
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
python=${3:-}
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
# A program of one's own finds the shipped data where the package was installed, with no
# SHAKEARRAY_DATA_DIR and from another folder (the prefix is not the configured one).
for e in example_01_own_compensator example_02_drive_iteration example_03_tune; do
  (cd / && env -u SHAKEARRAY_DATA_DIR "$tmp/examples/$e" | tail -1)
done
# The installed tool finds its data beside itself (bin/../share/shakearray).
(cd "$tmp" && "$prefix/bin/shakearray" simulate --no-plots --set simulate.pad_s=0.5 --out "$tmp/run" | tail -1)
[ -s "$tmp/run/metrics.json" ] || { echo "install_test: the installed tool wrote no metrics.json"; exit 1; }
if [ -n "$python" ]; then
  # `cmake --install` put the package where Debian's python3 looks under a prefix
  # (lib/python3.X/dist-packages); it finds its data relative to itself.
  pydir=$(ls -d "$prefix"/lib/python3*/dist-packages 2>/dev/null | head -1)
  [ -n "$pydir" ] && [ -e "$pydir/shakearray/__init__.py" ] || { echo "install_test: the Python package was not installed"; exit 1; }
  so=$(ls "$pydir"/shakearray/_core*.so)
  if strings "$so" | grep -q -e "$src" -e "$build"; then
    echo "install_test: $so holds a source or build path:"; strings "$so" | grep -e "$src" -e "$build" | head -3; exit 1
  fi
  (cd "$tmp" && env -u SHAKEARRAY_DATA_DIR PYTHONPATH="$pydir" "$python" -c "
import shakearray as sa
assert sa.__file__.startswith('$pydir'), sa.__file__
r = sa.simulate(sa.Config.default().set('simulate.time_scale', 0.25))
assert r.status == 'ok', r.status
print('install_test: python module', sa.__version__, 'ran', r.samples, 'samples')")
fi
echo "install_test: ok"
