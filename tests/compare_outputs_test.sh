#!/usr/bin/env bash
# `relief compare -o DIR`: refused before any render when one of DIR's outputs (report.json, sheet.png,
# <mode>.exr, ...) is one of the scene's inputs (a scene named report.json was replaced by the report,
# a texture named bump.exr by the bump render), or when DIR is a file; --seed 2147483647 (whose noise
# render's seed + 1 is past --seed's range) renders, where it failed after every mode had rendered.
# Runs on copies. Usage: compare_outputs_test.sh RELIEF OUT_DIR
set -u
relief=$1
root="$(cd "$(dirname "$0")/.." && pwd)"
work=$(mktemp -d "$2/compare_outputs.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cp "$root/scenes/assets/textures/relief_cobblestone/cobblestone_vector_tangent.exr" "$work/bump.exr"
cp "$root/scenes/assets/textures/relief_cobblestone/cobblestone_height.png" "$work/height.png"
cat > "$work/report.json" <<'JSON'
{ "relief": 1, "film": { "width": 16, "height": 16 },
  "textures": { "v": { "file": "bump.exr", "colorspace": "linear" }, "h": { "file": "height.png", "colorspace": "linear" } },
  "materials": { "m": { "base_color": "v", "height": { "texture": "h", "scale": 0.05 }, "detail": "displacement" } },
  "objects": [ { "name": "plane", "material": "m",
                 "mesh": { "positions": [[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], "faces": [[0, 3, 2, 1]],
                           "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]], "uv_faces": [[0, 3, 2, 1]] },
                 "subdivision": { "scheme": "bilinear", "level": 2 } } ] }
JSON
sums() { md5sum "$work/bump.exr" "$work/height.png" "$work/report.json"; }
before=$(sums)
expect_refused() {  # what, then the command
  local what=$1; shift
  message=$("$@" 2>&1) && fail "$what: exited 0"
  echo "$message"
  echo "$message" | grep -q -- "$what" || fail "message does not say: $what"
  echo "$message" | grep -q "compare: \[" && fail "$what: refused only after rendering"
  [ "$(sums)" = "$before" ] || fail "an input changed"
  [ -z "$(ls -A "$work" | grep -v -e '^bump.exr$' -e '^height.png$' -e '^report.json$' -e '^scene.json$' -e '^whole.exr$')" ] || fail "left behind: $(ls -A "$work")"
}
expect_refused "report.json: is one of the scene's inputs, and compare writes a file of this name" \
  "$relief" compare "$work/report.json" -o "$work" --spp 1 --modes none,displacement
cp "$work/report.json" "$work/scene.json"
expect_refused "bump.exr: is one of the scene's inputs, and compare writes a file of this name" \
  "$relief" compare "$work/scene.json" -o "$work" --spp 1
rm "$work/scene.json"
touch "$work/whole.exr"
expect_refused "whole.exr: is a file, not a folder" "$relief" compare "$work/report.json" -o "$work/whole.exr" --spp 1
# The largest --seed: the noise render's seed wraps to 0.
"$relief" compare "$work/report.json" -o "$work/seeded" --spp 1 --modes none,displacement --seed 2147483647 --quiet \
  >"$work/seed.log" 2>&1 || { cat "$work/seed.log"; fail "--seed 2147483647 failed"; }
[ -f "$work/seeded/report.json" ] || fail "no report with --seed 2147483647"
echo "outputs naming inputs and a file as the folder refused before rendering; the largest seed compares"
