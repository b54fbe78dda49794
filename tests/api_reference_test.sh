#!/usr/bin/env bash
# The API reference builds from the headers (docs/Doxyfile) and holds the main classes.
# Skipped (77), saying so, where doxygen is missing. Usage: api_reference_test.sh SOURCE_DIR
set -euo pipefail
src=$(cd "$1" && pwd)
command -v doxygen >/dev/null || { echo "api_reference_test: doxygen not installed (scripts/install-deps.sh installs it): skipped"; exit 77; }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/shakearray-doxygen.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
(cd "$src" && { cat docs/Doxyfile; echo "OUTPUT_DIRECTORY=$tmp"; } | doxygen - >"$tmp/log" 2>&1)
for page in index.html classshakearray_1_1Config.html classshakearray_1_1Compensator.html \
            classshakearray_1_1identify_1_1KindRegistry.html structshakearray_1_1tune_1_1TuneOptions.html; do
  [ -s "$tmp/html/$page" ] || { echo "api_reference_test: $page was not generated"; cat "$tmp/log"; exit 1; }
done
echo "api_reference_test: ok ($(ls "$tmp/html" | wc -l) pages)"
