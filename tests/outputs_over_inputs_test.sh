#!/usr/bin/env bash
# No output may replace one of the run's own inputs: a render over the scene's EXR texture, a baked
# normal map over the height map it is baked from, bench's JSON over the scene it measures or its
# textures, regress's test renders over their references, compare's reports over a scene. Each is
# refused before any work, and the input is left as it was. Runs on copies, so that a failure of
# this test cannot damage the repository's files. Usage: outputs_over_inputs_test.sh RELIEF OUT_DIR
set -u
relief=$1
root="$(cd "$(dirname "$0")/.." && pwd)"
work=$(mktemp -d "$2/outputs_over_inputs.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cp "$root/scenes/assets/textures/relief_cobblestone/cobblestone_vector_tangent.exr" "$work/vector.exr"
cp "$root/scenes/assets/textures/relief_cobblestone/cobblestone_height.png" "$work/height.png"
cat > "$work/scene.json" <<'JSON'
{ "relief": 1, "film": { "width": 16, "height": 16 },
  "textures": { "v": { "file": "vector.exr", "colorspace": "linear" }, "h": { "file": "height.png", "colorspace": "linear" } },
  "materials": { "m": { "base_color": "v", "height": { "texture": "h", "scale": 0.05 }, "detail": "displacement" } },
  "objects": [ { "name": "plane", "material": "m",
                 "mesh": { "positions": [[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], "faces": [[0, 3, 2, 1]],
                           "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]], "uv_faces": [[0, 3, 2, 1]] },
                 "subdivision": { "scheme": "bilinear", "level": 2 } } ] }
JSON
sums() { md5sum "$work/vector.exr" "$work/height.png" "$work/scene.json"; }
before=$(sums)
expect_refused() {  # what, then the command
  local what=$1; shift
  message=$("$@" 2>&1) && fail "$what: exited 0"
  echo "$message"
  echo "$message" | grep -q "$what" || fail "message does not say: $what"
  [ "$(sums)" = "$before" ] || fail "an input changed"
}
expect_refused "vector.exr: is one of the scene's inputs" "$relief" render "$work/scene.json" -o "$work/vector.exr" --spp 1 --quiet
expect_refused "height.png: is one of the scene's inputs" "$relief" bake-normal "$work/scene.json" -o "$work/height.png" --resolution 16 --quiet
expect_refused "scene.json: is one of the scenes to measure" "$relief" bench "$work/scene.json" --spp 1 --repeat 1 --min-seconds 0 --json "$work/scene.json"
expect_refused "height.png: is one of the scene's inputs" "$relief" bench "$work/scene.json" --spp 1 --repeat 1 --min-seconds 0 --json "$work/height.png"
# regress --output (or --report) in the references' folder wrote the test render over the reference,
# and the case passed against itself.
"$relief" render "$work/scene.json" -o "$work/plane.exr" --spp 1 --quiet
echo '{ "relief_suite": 1, "cases": [ { "name": "plane", "scene": "scene.json", "reference": "plane.exr", "spp": 1,
        "compare": { "metric": "rmse", "fail": 0.01 } } ] }' > "$work/suite.json"
reference=$(md5sum < "$work/plane.exr")
expect_refused "plane.exr: would replace the reference of case 'plane'" "$relief" regress "$work/suite.json" --output "$work"
expect_refused "plane.exr: would replace the reference of case 'plane'" "$relief" regress "$work/suite.json" --report "$work"
expect_refused "plane.exr: would replace the reference of case 'plane'" "$relief" regress "$work/suite.json" --output "$work" --measure 2
[ "$(md5sum < "$work/plane.exr")" = "$reference" ] || fail "the reference was replaced"
# A case named after one of its scene's textures: the test render would replace the texture.
echo '{ "relief_suite": 1, "cases": [ { "name": "vector", "scene": "scene.json", "reference": "plane.exr", "spp": 1,
        "compare": { "metric": "rmse", "fail": 0.01 } } ] }' > "$work/texture_suite.json"
expect_refused "vector.exr: exists and is not a test render of case 'vector'" "$relief" regress "$work/texture_suite.json" --output "$work"
# An output that is a FIFO (or a device: as root, --json /dev/full made /dev/full a JSON file) is not
# replaced by a plain file.
mkfifo "$work/fifo.json"
expect_refused "fifo.json: is not a regular file" "$relief" bench "$work/scene.json" --spp 1 --repeat 1 --min-seconds 0 --json "$work/fifo.json"
[ -p "$work/fifo.json" ] || fail "the FIFO was replaced"
# A scene through a pipe is read once (render_hash keeps its hash), and renders.
"$relief" render <(cat "$work/scene.json") -o "$work/piped.exr" --spp 1 --quiet 2>"$work/piped.log"
grep -q "texture file not found: /dev/fd/" "$work/piped.log" ||
  { cat "$work/piped.log"; fail "a piped scene was not read (its relative texture names resolve from /dev/fd)"; }
# bench --scaling reads the cow scene and two more Spot cages, from a copy of the repository's scenes.
mkdir -p "$work/repo" && cp -r "$root/scenes" "$work/repo/"
cage=scenes/assets/subdiv/keenan_spot/spot_control_mesh.obj
cage_sum=$(md5sum < "$work/repo/$cage")
(cd "$work/repo" && expect_refused "spot_control_mesh.obj: is one of the files the scaling tables read" "$relief" bench --scaling $cage --repeat 1) || exit 1
[ "$(md5sum < "$work/repo/$cage")" = "$cage_sum" ] || fail "bench --scaling replaced a cage it reads"
# compare renders each mode in a process of its own: a pipe would be empty for them.
expect_refused "cannot read a pipe again: give the scene as a file" "$relief" compare <(cat "$work/scene.json") -o "$work/compare" --spp 1 --quiet
# compare -o DIR writes DIR/<mode>.exr, sheet.png and report.json/.md: a scene named report.json there
# was replaced by the report, a texture bump.exr by the bump render. Both are refused before any
# render, as is a DIR that is a file; the largest --seed (its noise render's seed + 1 is past --seed's
# range, found after every mode had rendered) wraps, and compares.
compare_refused() {  # what, then the command
  local what=$1; shift
  expect_refused "$what" "$@"
  echo "$message" | grep -q "compare: \[" && fail "$what: refused only after rendering"
  return 0
}
cp "$work/scene.json" "$work/report.json"
compare_refused "report.json: is one of the scene's inputs, and compare writes a file of this name" \
  "$relief" compare "$work/report.json" -o "$work" --spp 1 --modes none,displacement
sed 's/vector\.exr/bump.exr/' "$work/scene.json" > "$work/bump_scene.json" && cp "$work/vector.exr" "$work/bump.exr"
bump=$(md5sum < "$work/bump.exr")
compare_refused "bump.exr: is one of the scene's inputs, and compare writes a file of this name" \
  "$relief" compare "$work/bump_scene.json" -o "$work" --spp 1
[ "$(md5sum < "$work/bump.exr")" = "$bump" ] || fail "compare replaced the texture bump.exr"
touch "$work/whole.exr"
compare_refused "whole.exr: is a file, not a folder" "$relief" compare "$work/scene.json" -o "$work/whole.exr" --spp 1
ls -A "$work" | grep -q '^\.compare' && fail "compare left its staging folder behind"
"$relief" compare "$work/scene.json" -o "$work/seeded" --spp 1 --modes none,displacement --seed 2147483647 --quiet \
  >"$work/seed.log" 2>&1 || { cat "$work/seed.log"; fail "compare --seed 2147483647 failed"; }
[ -f "$work/seeded/report.json" ] || fail "no report with --seed 2147483647"
echo "every output naming an input was refused, and the inputs are unchanged"
