#!/usr/bin/env bash
# An output's extension is read in any case, by the checks and the writers alike: a normal map baked to
# `.Png` is the 16-bit PNG a `.png` gets (it was written with 8 bits). Usage: extension_case_test.sh RELIEF OUT_DIR
set -u
relief=$1 out=$2
cd "$(dirname "$0")/.."
fail() { echo "FAIL: $*"; exit 1; }
rm -f "$out/mixed_case.Png"
"$relief" bake-normal scenes/showcase/wall.json -o "$out/mixed_case.Png" --resolution 16 --quiet || fail "bake-normal -o .Png exited $?"
oiiotool --info "$out/mixed_case.Png" | grep -q "uint16" || { oiiotool --info "$out/mixed_case.Png"; fail "not a 16-bit PNG"; }
echo "a .Png normal map is 16-bit"
