#!/usr/bin/env bash
# Ctrl-C during a render: relief finishes the tiles in flight, writes the partial image with metadata
# saying it is incomplete and how many samples it holds, and exits 130. Usage: sigint_test.sh RELIEF OUT_DIR
set -u
relief=$1 out=$2/sigint.exr
rm -f "$out"
cd "$(dirname "$0")/.."
"$relief" render scenes/tests/materials.json -o "$out" --spp 3000 --quiet &
pid=$!
sleep 2
kill -INT $pid
wait $pid
code=$?
[ "$code" -eq 130 ] || { echo "exit $code, expected 130"; exit 1; }
[ -f "$out" ] || { echo "no partial image written"; exit 1; }
info=$(oiiotool --info -v "$out")
echo "$info" | grep -q 'relief:complete: "false"' || { echo "metadata does not say incomplete:"; echo "$info" | grep relief:; exit 1; }
echo "$info" | grep -E 'relief:(tiles_rendered|samples)'
# The progress of an interrupted render says how far it got: it printed 100% for the partial image.
log=$2/sigint_progress.log
"$relief" render scenes/tests/materials.json -o "$2/sigint_tile.exr" --spp 3000 --tile 0/2 2> "$log" &
pid=$!
# Once the first tile is done the handler is there (a background job's SIGINT is ignored until then).
for _ in $(seq 600); do grep -q "^rendering: " "$log" && break; sleep 0.1; done
kill -INT $pid
wait $pid
code=$?
[ "$code" -eq 130 ] || { echo "--tile: exit $code, expected 130"; cat "$log"; exit 1; }
grep -Eq "^rendering: stopped at [0-9]{1,2}% " "$log" || { echo "no 'stopped at' below 100%:"; cat "$log"; exit 1; }
if grep -q "100%" "$log"; then echo "an interrupted render's progress said 100%:"; cat "$log"; exit 1; fi
echo "partial image written, exit 130; progress stopped where the render did"
