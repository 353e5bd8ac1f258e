#!/usr/bin/env bash
# Frames: `--frames 1..8` writes one numbered EXR per frame of the scene's animation; a frame rendered
# on its own (one cluster task) is bit-identical to the same frame of the sequence; frames differ;
# a frame splits into tiles that merge back bit for bit, and tiles of two frames are refused; a scene
# given through a pipe renders every frame.
# Usage: frames_test.sh RELIEF OUT_DIR
set -eu
relief=$1 out=$2/frames
rm -rf "$out" && mkdir -p "$out"
cd "$(dirname "$0")/.."
scene=scenes/tests/turntable.json
channels=R,G,B,A,albedo.R,albedo.G,albedo.B,N.X,N.Y,N.Z,Ng.X,Ng.Y,Ng.Z,Z,dicing,displacement
same() { "$relief" diff "$1" "$2" --fail 0 --channels $channels | grep -q "max |a-b| 0$"; }
"$relief" render $scene --frames 1..8 -o "$out/seq_####.exr" --quiet
for f in 1 2 3 4 5 6 7 8; do [ -f "$out/seq_000$f.exr" ] || { echo "frame $f missing"; exit 1; }; done
"$relief" render $scene --frames 5 -o "$out/one_#.exr" --quiet
same "$out/one_5.exr" "$out/seq_0005.exr" || { echo "frame 5 alone differs from frame 5 of the sequence"; exit 1; }
if same "$out/seq_0001.exr" "$out/seq_0008.exr"; then echo "frames 1 and 8 are identical: nothing animated"; exit 1; fi
oiiotool --info -v "$out/seq_0005.exr" | grep -q 'relief:frame: "5"' || { echo "no relief:frame metadata"; exit 1; }
for k in 0 1; do "$relief" render $scene --frames 5 --tile $k/2 -o "$out/tile${k}_####.exr" --quiet; done
"$relief" merge "$out/tile0_0005.exr" "$out/tile1_0005.exr" -o "$out/merged.exr"
same "$out/merged.exr" "$out/seq_0005.exr" || { echo "merged tiles of frame 5 differ from frame 5"; exit 1; }
"$relief" render $scene --frames 4 --tile 1/2 -o "$out/tile1_####.exr" --quiet
if "$relief" merge "$out/tile0_0005.exr" "$out/tile1_0004.exr" -o "$out/refused.exr" 2>/dev/null; then
  echo "tiles of frames 5 and 4 were merged"; exit 1
fi
# A scene through a pipe gives its bytes once: every frame after the first read an empty scene.
# (The mesh path made absolute: a piped scene's relative paths start from /dev/fd.)
sed "s|\"cube.obj\"|\"$PWD/scenes/tests/cube.obj\"|" $scene > "$out/absolute.json"
"$relief" render <(cat "$out/absolute.json") --frames 4..5 -o "$out/piped_####.exr" --quiet
same "$out/piped_0005.exr" "$out/seq_0005.exr" || { echo "frame 5 of a piped scene differs from frame 5"; exit 1; }
# Every frame's outputs are checked before the first frame renders: with only fa_1/ there, frame 1
# was rendered and written, and frame 2 failed on its missing folder.
mkdir -p "$out/fa_1"
if "$relief" render $scene --frames 1..3 -o "$out/fa_#/x.exr" --quiet 2>"$out/fa.log"; then echo "frames into missing folders rendered"; exit 1; fi
grep -q "fa_2/x.exr: output folder does not exist" "$out/fa.log" || { cat "$out/fa.log"; exit 1; }
[ ! -e "$out/fa_1/x.exr" ] || { echo "frame 1 was rendered before frame 2's missing folder was found"; exit 1; }
# Every key is checked before the first frame, as a render without --frames checks them: a bad key at
# frame 4 let --frames 3 pass, and --frames 2..4 wrote frames 2 and 3 before failing.
grep -v '^ *//' $scene | jq --arg mesh "$PWD/scenes/tests/cube.obj" \
  '(.objects[] | select(.mesh == "cube.obj") | .mesh) = $mesh
   | .animation.keys += [{"frame": 900, "materials": {"clay": {"base_color": [0.5, 0.5, 0.5]}}},
                         {"frame": 1000, "materials": {"clay": {"base_color": "nosuch"}}}]' > "$out/badkey.json"
if "$relief" render "$out/badkey.json" --frames 1..2 -o "$out/bk_#.exr" --quiet 2>"$out/bk.log"; then echo "a bad key at frame 1000 passed --frames 1..2"; exit 1; fi
grep -q "frame 1000" "$out/bk.log" || { cat "$out/bk.log"; exit 1; }
[ ! -e "$out/bk_1.exr" ] || { echo "frame 1 was rendered before the bad key was found"; exit 1; }
# Every frame, not only every key, is loaded and checked before the first renders: values that go
# wrong between keys (from meets to at frame 2) and an output that is one of a frame's inputs (frame
# 2's name is the floor's texture) stopped the run after frame 1 was written.
grep -v '^ *//' $scene | jq --arg mesh "$PWD/scenes/tests/cube.obj" \
  '(.objects[] | select(.mesh == "cube.obj") | .mesh) = $mesh | .camera.to = [0, 0, 0]
   | .animation = {"keys": [{"frame": 1, "camera": {"from": [0, 0, 5]}}, {"frame": 3, "camera": {"from": [0, 0, -5]}}]}' > "$out/meet.json"
if "$relief" render "$out/meet.json" --frames 1..3 -o "$out/meet_#.exr" --quiet 2>"$out/meet.log"; then echo "from met to at frame 2, and it rendered"; exit 1; fi
grep -q "frame 2: camera: 'from' and 'to' are the same point" "$out/meet.log" || { cat "$out/meet.log"; exit 1; }
[ ! -e "$out/meet_1.exr" ] || { echo "frame 1 was rendered before frame 2's camera was found degenerate"; exit 1; }
"$relief" render $scene -o "$out/tex_2.exr" --width 8 --height 8 --spp 1 --quiet
grep -v '^ *//' $scene | jq --arg mesh "$PWD/scenes/tests/cube.obj" --arg texture "$out/tex_2.exr" \
  '(.objects[] | select(.mesh == "cube.obj") | .mesh) = $mesh | .textures = {"t": {"file": $texture, "colorspace": "linear"}}
   | .materials.floor.base_color = "t"' > "$out/textured.json"
if "$relief" render "$out/textured.json" --frames 1..3 -o "$out/tex_#.exr" --quiet 2>"$out/tex.log"; then echo "frame 2 was written over its texture"; exit 1; fi
grep -q "tex_2.exr: is one of the scene's inputs" "$out/tex.log" || { cat "$out/tex.log"; exit 1; }
[ ! -e "$out/tex_1.exr" ] || { echo "frame 1 was rendered before frame 2's output was found to be an input"; exit 1; }
echo "8 frames written; a lone frame equals the sequence's bit for bit; tiles of a frame merge exactly; mixed frames refused;"\
  "a piped scene renders every frame; missing folders of later frames, bad keys, bad values between keys and"\
  "outputs over inputs refused before rendering"
