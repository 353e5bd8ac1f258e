#!/usr/bin/env bash
# A malformed suite is refused before any case renders, exit 2, with a message naming the suite file
# and the key: wrong types (nlohmann's words named neither), a patch nested 100,000 deep (it crashed),
# a patch that breaks its scene (blamed on the scene), no cases, --output naming a file. And --update
# of a suite named without a folder records the scene the reference was made from (it recorded "").
# Usage: regress_suite_test.sh RELIEF OUT_DIR
set -u
relief=$1 out=$2/regress_suite
rm -rf "$out" && mkdir -p "$out"
cd "$(dirname "$0")/.."
scene=$PWD/scenes/tests/materials.json
fail() { echo "$1"; exit 1; }
# suite NAME CASE-KEYS: a one-case suite whose case has these keys besides a name, scene and reference.
suite() {
  printf '{ "relief_suite": 1, "cases": [ { "name": "m", "scene": "%s", "reference": "m.exr", %s } ] }\n' "$scene" "$2" > "$out/$1.json"
}
# refused NAME MESSAGE [ARGS]: exit 2 and a message matching MESSAGE (an extended regular expression).
refused() {
  local name=$1 message=$2
  shift 2
  "$relief" regress "$out/$name.json" "$@" > "$out/$name.log" 2>&1
  local code=$?
  [ $code -eq 2 ] || fail "$name: exit $code, expected 2: $(cat "$out/$name.log")"
  grep -Eq "$message" "$out/$name.log" || fail "$name: expected /$message/, got: $(cat "$out/$name.log")"
}
suite spp_string '"spp": "x", "compare": { "metric": "rmse", "fail": 1 }'
refused spp_string "$out/spp_string.json: case 'm'\.spp: expected an integer in \[1, 16777216\], not \"x\""
# Whole numbers written as floats (Python's json writes 64.0) are integers, as in a scene; fractions are not.
suite spp_fraction '"spp": 64.5, "compare": { "metric": "rmse", "fail": 1 }'
refused spp_fraction "$out/spp_fraction.json: case 'm'\.spp: expected an integer in \[1, 16777216\], not 64\.5"
suite downsample_fraction '"compare": { "metric": "rmse", "fail": 1, "downsample": 2.5 }'
refused downsample_fraction "downsample_fraction.json: case 'm'\.compare\.downsample: expected an integer in \[1, 1024\], not 2\.5"
suite width_fraction '"render": { "width": 16.5 }, "compare": { "metric": "rmse", "fail": 1 }'
refused width_fraction "width_fraction.json: case 'm'\.render\.width: expected an integer in \[1, 32768\], not 16\.5"
printf '{ "relief_suite": 1.0, "cases": [ { "name": "m", "scene": "%s", "reference": "floats.exr", "spp": 1.0, "seed": 3.0,
  "reference_spp": 1.0, "full_spp": 2.0, "render": { "width": 16.0, "height": 12.0, "max_bounces": 2.0 },
  "compare": { "metric": "idiff", "fail": 1, "failpercent": 100, "downsample": 2.0 } } ] }\n' "$scene" > "$out/floats.json"
"$relief" regress "$out/floats.json" --update --quiet > "$out/floats_update.log" 2>&1 || fail "whole floats, --update: $(cat "$out/floats_update.log")"
"$relief" regress "$out/floats.json" > "$out/floats.log" 2>&1 || fail "whole floats: $(cat "$out/floats.log")"
grep -q "1 cases: 1 passed" "$out/floats.log" || fail "whole floats: $(cat "$out/floats.log")"
suite fail_string '"compare": { "metric": "rmse", "fail": "0.1" }'
refused fail_string "fail_string.json: case 'm'\.compare\.fail: expected a number, 0 or more, not \"0\.1\""
printf '{ "relief_suite": 1, "cases": [ { "name": 5, "scene": "%s", "reference": "m.exr" } ] }\n' "$scene" > "$out/name_number.json"
refused name_number "name_number.json: cases\[0\]\.name: expected a string, not 5"
printf '{ "relief_suite": 1, "cases": [] }\n' > "$out/no_cases.json"
refused no_cases "no_cases.json: cases: the suite has no cases"
suite patch_breaks '"compare": { "metric": "rmse", "fail": 1 }, "patch": { "render": { "spp": "x" } }'
refused patch_breaks "patch_breaks.json: cases\[0\]\.patch: the patched scene is invalid: .*materials.json: render\.spp"
# 100,000 deep: nlohmann::json's copy and merge_patch recurse, and the stack overflowed.
deep=$(printf '{"a":%.0s' $(seq 100000))1$(printf '}%.0s' $(seq 100000))
suite deep_patch "\"compare\": { \"metric\": \"rmse\", \"fail\": 1 }, \"patch\": $deep"
refused deep_patch "deep_patch.json: cases\[0\]\.patch: nested deeper than 1000 levels"
suite good '"compare": { "metric": "rmse", "fail": 1 }'
touch "$out/a_file"
refused good "a_file: --output must be a folder, and this is a file" --output "$out/a_file"
# A suite named without a folder: the scene was recorded relative to "", as "".
printf '{ "relief_suite": 1, "cases": [ { "name": "m", "scene": "%s", "reference": "here.exr", "reference_spp": 1,
  "render": { "width": 16, "height": 12 }, "compare": { "metric": "rmse", "fail": 1 } } ] }\n' "$scene" > "$out/update.json"
(cd "$out" && "$relief" regress update.json --update --quiet) || fail "--update failed"
recorded=$(oiiotool --info -v "$out/here.exr" | grep 'relief:scene:')
echo "$recorded" | grep -q 'scenes/tests/materials.json"' || fail "--update recorded the scene as: $recorded"
echo "whole floats read as integers, fractions refused; wrong types, a deep patch, a breaking patch, no cases and a file as --output refused naming the suite and key;"\
  "--update beside the suite records its scene"
