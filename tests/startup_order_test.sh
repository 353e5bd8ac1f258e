#!/usr/bin/env bash
# The libraries CMakeLists.txt links first (RELIEF_EARLY_LIBRARIES, for start-up time) must be the
# first entries of the program's dynamic section, in that order: that order is the dynamic loader's
# search order. Fails when the link options are lost or the build system reorders them.
#   usage: startup_order_test.sh PROGRAM LIBRARY...
set -euo pipefail
program=$1
shift
expected=()
for library in "$@"; do expected+=("$(basename "$library")"); done
mapfile -t needed < <(readelf -d "$program" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
for i in "${!expected[@]}"; do
  if [ "${needed[$i]:-}" != "${expected[$i]}" ]; then
    echo "startup_order_test: $program: dynamic dependency $((i + 1)) is '${needed[$i]:-none}', expected '${expected[$i]}'" >&2
    echo "needed: ${needed[*]}" >&2
    exit 1
  fi
done
echo "startup_order_test: the first ${#expected[@]} dependencies of $program are the early-loaded libraries"
