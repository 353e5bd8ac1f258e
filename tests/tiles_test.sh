#!/usr/bin/env bash
# Tiles merge into the whole image bit for bit: a scene rendered whole and as 4 bands (--tile K/4)
# merged by `relief merge` must have identical pixels in every channel; a missing tile, an overlap and
# a tile of another render must be refused. Usage: tiles_test.sh RELIEF OUT_DIR
set -eu
relief=$1 out=$2/tiles
rm -rf "$out" && mkdir -p "$out"
cd "$(dirname "$0")/.."
scene=scenes/tests/subdiv_creases.json
"$relief" render $scene -o "$out/whole.exr" --spp 4 --quiet
for k in 0 1 2 3; do "$relief" render $scene -o "$out/tile$k.exr" --spp 4 --tile $k/4 --quiet; done
"$relief" merge "$out"/tile{0,1,2,3}.exr -o "$out/merged.exr"
"$relief" diff "$out/merged.exr" "$out/whole.exr" --fail 0 \
  --channels R,G,B,A,albedo.R,albedo.G,albedo.B,N.X,N.Y,N.Z,Ng.X,Ng.Y,Ng.Z,Z,dicing,displacement | grep -q "max |a-b| 0$" \
  || { echo "merged tiles differ from the whole render"; exit 1; }
expect_refusal() {
  if "$relief" merge "$@" -o "$out/refused.exr" 2>"$out/err"; then echo "merge accepted: $*"; exit 1; fi
  [ ! -f "$out/refused.exr" ] || { echo "a refused merge wrote its output"; exit 1; }
}
expect_refusal "$out"/tile{0,1,2}.exr                    # a gap
expect_refusal "$out"/tile{0,0,1,2,3}.exr                # an overlap
"$relief" render $scene -o "$out/other3.exr" --spp 8 --tile 3/4 --quiet
expect_refusal "$out"/tile{0,1,2}.exr "$out/other3.exr"  # another render (other spp)
# --max-level changes the tessellation, hence the pixels: it was left out of the hash.
"$relief" render $scene -o "$out/level3.exr" --spp 4 --tile 3/4 --max-level 1 --quiet
expect_refusal "$out"/tile{0,1,2}.exr "$out/level3.exr"
# The merged image's counters are the tiles' sums, not the first tile's.
attribute() { oiiotool --info -v "$1" | sed -n "s/^ *relief:$2: \"\(.*\)\"$/\1/p"; }
[ "$(attribute "$out/merged.exr" samples)" = "$(attribute "$out/whole.exr" samples)" ] ||
  { echo "merged relief:samples $(attribute "$out/merged.exr" samples), the whole render's $(attribute "$out/whole.exr" samples)"; exit 1; }
tiles=$(for k in 0 1 2 3; do attribute "$out/tile$k.exr" tiles_rendered; done | awk -F/ '{ a += $1; b += $2 } END { print a "/" b }')
[ "$(attribute "$out/merged.exr" tiles_rendered)" = "$tiles" ] ||
  { echo "merged relief:tiles_rendered $(attribute "$out/merged.exr" tiles_rendered), the tiles' $tiles"; exit 1; }
awk -v merged="$(attribute "$out/merged.exr" render_time_seconds)" -v first="$(attribute "$out/tile0.exr" render_time_seconds)" \
  'BEGIN { exit !(merged > first) }' || { echo "merged render time is the first tile's"; exit 1; }
# A glTF's external buffer (.bin: its vertices) changed between tiles: another scene (only the .gltf
# and its textures were hashed).
mkdir -p "$out/box" && cp scenes/assets/gltf/BoxTextured/* "$out/box/"
for k in 0 1; do "$relief" render "$out/box/BoxTextured.gltf" -o "$out/box$k.exr" --width 16 --height 16 --spp 1 --tile $k/2 --quiet; done
"$relief" merge "$out/box0.exr" "$out/box1.exr" -o "$out/box.exr" || { echo "the glTF's tiles did not merge"; exit 1; }
byte=$(od -An -tu1 -j300 -N1 "$out/box/BoxTextured0.bin" | tr -d ' ')  # the lowest byte of a vertex coordinate
printf "\\x$(printf %02x $((byte ^ 1)))" | dd of="$out/box/BoxTextured0.bin" bs=1 seek=300 conv=notrunc status=none
"$relief" render "$out/box/BoxTextured.gltf" -o "$out/box1.exr" --width 16 --height 16 --spp 1 --tile 1/2 --quiet
expect_refusal "$out/box0.exr" "$out/box1.exr"
grep -q "box1.exr: from another render" "$out/err" || { cat "$out/err"; exit 1; }
# A tile rendered after the scene's texture changed is another render too (the hash covered only the
# scene file and the settings, and the merge was half red, half green).
mkdir -p "$out/textured"
cp scenes/assets/textures/relief_cobblestone/cobblestone_height.png "$out/textured/t.png"
cat > "$out/textured/s.json" <<'JSON'
{ "relief": 1, "film": { "width": 16, "height": 16 }, "textures": { "t": { "file": "t.png" } },
  "materials": { "m": { "base_color": "t" } },
  "objects": [ { "name": "quad", "material": "m", "mesh": { "positions": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
                 "faces": [[0, 1, 2, 3]], "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]], "uv_faces": [[0, 1, 2, 3]] } } ] }
JSON
"$relief" render "$out/textured/s.json" -o "$out/textured0.exr" --spp 1 --tile 0/2 --quiet
cp scenes/assets/subdiv/keenan_spot/spot_texture.png "$out/textured/t.png"
"$relief" render "$out/textured/s.json" -o "$out/textured1.exr" --spp 1 --tile 1/2 --quiet
expect_refusal "$out/textured0.exr" "$out/textured1.exr"
# The same scene named two ways (relative, absolute) is the same render: its tiles merge.
"$relief" render "$out/textured/s.json" -o "$out/spelled0.exr" --spp 1 --tile 0/2 --quiet
(cd "$out" && "$relief" render textured/s.json -o "$out/spelled1.exr" --spp 1 --tile 1/2 --quiet)
"$relief" merge "$out/spelled0.exr" "$out/spelled1.exr" -o "$out/spelled.exr" || { echo "one scene named two ways did not merge"; exit 1; }
# Two tiles of the same size at other places hold other pixels: diff refuses to compare them.
"$relief" render $scene -o "$out/left.exr" --spp 1 --region 0,0,16,16 --quiet
"$relief" render $scene -o "$out/right.exr" --spp 1 --region 16,0,32,16 --quiet
if "$relief" diff "$out/left.exr" "$out/right.exr" --fail 1e9 >"$out/diff.log" 2>&1; then echo "diff compared two different tiles"; exit 1; fi
grep -q "data window mismatch: .*left.exr' holds pixels 0,0 to 16,16, .*right.exr' holds 16,0 to 32,16" "$out/diff.log" \
  || { cat "$out/diff.log"; exit 1; }
echo "4 tiles merged bit-identical to the whole render, with the tiles' counters summed; gap, overlap, foreign tile, another --max-level,"\
  "a tile of a changed texture or glTF buffer refused; tiles at other places not compared"
