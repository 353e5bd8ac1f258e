#!/usr/bin/env bash
# Ranks the shared libraries a program loads by how many symbol references the dynamic loader binds
# to each at start-up, most first, with each one's place in the load order. The loader searches the
# libraries in load order for every reference, so one that takes many bindings but loads late makes
# start-up slow; the top of this list is what CMakeLists.txt links first (RELIEF_EARLY_LIBRARIES).
#   usage: scripts/rank_startup_libraries.sh build/renderer/relief [count]
set -euo pipefail
program=${1:?usage: $0 PROGRAM [COUNT]}
count=${2:-20}
log=$(mktemp -d)
trap 'rm -rf "$log"' EXIT
LD_DEBUG=bindings LD_DEBUG_OUTPUT="$log/bindings" "$program" --help >/dev/null 2>&1 || true
LD_TRACE_LOADED_OBJECTS=1 "$program" | awk '{print $1}' >"$log/order"
awk 'FNR == NR { place[$1] = FNR; next }
     match($0, /binding file [^ ]+ \[[0-9]+\] to [^ ]+/) {
       n = split(substr($0, RSTART, RLENGTH), w, " "); target = w[n]
       k = split(target, parts, "/"); bound[parts[k]]++; path[parts[k]] = target
     }
     END { for (lib in bound) printf "%d\t%s\t%s\n", bound[lib], (lib in place ? place[lib] : "-"), path[lib] }' \
  "$log/order" "$log"/bindings.* | sort -rn | head -n "$count" |
  awk 'BEGIN { print "bindings\tload order\tlibrary" } { print }'
