#!/usr/bin/env bash
# Layers point one way (README, "Layout"): core <- compensators <- identify, iterate, tune <- experiments <- apps, python
# (identify, iterate and tune are siblings: none includes another; iterate and tune link core only).
# Fails naming every include that points upward. Usage: layers_test.sh SOURCE_DIR
set -uo pipefail
src=$1
fail=0
check() {
  local layer=$1
  shift
  for f in "$src/$layer"/*.hpp "$src/$layer"/*.cpp "$src/$layer"/*.in; do
    [ -e "$f" ] || continue
    for up in "$@"; do
      if grep -n "#include \"shakearray/$up/" "$f"; then
        echo "layers_test: ${f#"$src"/} includes shakearray/$up/, a layer above $layer"
        fail=1
      fi
    done
  done
}
check core compensators identify iterate tune experiments apps
check compensators identify iterate tune experiments apps
check identify iterate tune experiments apps
check iterate compensators identify tune experiments apps
check tune compensators identify iterate experiments apps
check experiments apps python
check apps python
check python apps
[ $fail -eq 0 ] && echo "layers_test: ok"
exit $fail
