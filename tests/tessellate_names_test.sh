#!/usr/bin/env bash
# `relief tessellate` writes each object's name on its `o` line: a name with newlines must stay on
# that line (as \x0A), or the rest of it is read as OBJ statements. Usage: tessellate_names_test.sh RELIEF OUT_DIR
set -u
relief=$1 out=$2/tessellate_names.obj
cd "$(dirname "$0")/.."
"$relief" tessellate tests/bad_inputs/name_newline.json -o "$out" --quiet || { echo "FAIL: tessellate exited $?"; exit 1; }
grep -q '^o evil\\x0Av 9 9 9\\x0Af 1 2 3$' "$out" || { echo "FAIL: the name is not on its o line:"; head -5 "$out"; exit 1; }
grep -q '^v 9 9 9' "$out" && { echo "FAIL: the name's text became a vertex"; exit 1; }
[ "$(grep -c '^v ' "$out")" -eq 3 ] || { echo "FAIL: expected the triangle's 3 vertices"; exit 1; }
echo "the name stayed on its o line"
