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
for e in example_01_own_compensator example_03_fit_from_csv example_04_fit_from_dspace_mat example_06_drive_iteration example_07_tune; do
  (cd / && env -u SHAKEARRAY_DATA_DIR "$tmp/examples/$e" | tail -1)
done
# A plugin built out of the project against the package (example 02, with
# shakearray_add_compensator_plugin) runs in the installed tool's subcommands.
plugin="$tmp/examples/example_02_lead_plugin.so"
[ -f "$plugin" ] || { echo "install_test: the example plugin was not built"; exit 1; }
sa="$prefix/bin/shakearray"
(cd "$tmp" && "$sa" simulate --no-plots --plugin "$plugin" --set compensator.name=lead --set simulate.time_scale=0.25 \
  --out "$tmp/plugin_run" | tail -1)
grep -q '"sha256"' "$tmp/plugin_run/config.json" || { echo "install_test: config.json names no plugin"; exit 1; }
(cd "$tmp" && "$sa" freq --no-plots --plugin "$plugin" --set compensator.name=lead --set freq.points=5 --out "$tmp/plugin_freq" | tail -1)
printf '[suite]\nname = "p"\nset = ["simulate.time_scale=0.1"]\n[axes]\ncompensators = [{ name = "none" }, { name = "lead" }]\n' \
  > "$tmp/plugin_suite.toml"
(cd "$tmp" && "$sa" bench --no-plots --plugin "$plugin" --suite "$tmp/plugin_suite.toml" --jobs 2 --out "$tmp/plugin_bench" | tail -1)
[ "$(grep -c ',lead,' "$tmp/plugin_bench/results.csv")" = 1 ] || { echo "install_test: the plugin's bench row is missing"; exit 1; }
(cd "$tmp" && "$sa" tune --no-plots --plugin "$plugin" --set compensator.name=lead --set simulate.time_scale=0.1 \
  --set 'tune.parameters=["compensator.zero_hz"]' --set 'tune.lower=[20.0]' --set 'tune.upper=[40.0]' \
  --set tune.max_evaluations=4 --out "$tmp/plugin_tune" | tail -1)
grep -q 'zero_hz' "$tmp/plugin_tune/tuned.toml" || { echo "install_test: tune wrote no zero_hz"; exit 1; }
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
