#!/usr/bin/env bash
# A film too large for the memory there is: relief says "out of memory" with what to lower, exits 1
# and writes nothing (the allocation throws std::bad_alloc under an 8 GiB address-space limit).
# Usage: out_of_memory_test.sh RELIEF OUT_DIR
set -u
relief=$1 out=$2/out_of_memory.exr
rm -f "$out"
cd "$(dirname "$0")/.."
message=$( (ulimit -v 8000000; "$relief" render scenes/tests/materials.json --width 32768 --height 32768 --spp 1 \
            -o "$out" --quiet) 2>&1)
code=$?
[ "$code" -eq 1 ] || { echo "exit $code, expected 1: $message"; exit 1; }
echo "$message" | grep -q "out of memory: the scene, its textures, its tessellation or the film needs more" || { echo "message: $message"; exit 1; }
[ ! -e "$out" ] || { echo "an output file was written"; exit 1; }
echo "$message"
