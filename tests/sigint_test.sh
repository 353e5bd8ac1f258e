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
echo "partial image written, exit 130"
