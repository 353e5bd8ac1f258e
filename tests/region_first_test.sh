#!/usr/bin/env bash
# A malformed --region or --tile is refused before the scene is tessellated (it was said only after):
# the scene here cannot be tessellated within its triangle budget, so a region checked after the
# tessellation is reported as that error instead. Usage: region_first_test.sh RELIEF OUT_DIR
set -u
relief=$1 out=$2/region_first
rm -rf "$out" && mkdir -p "$out"
fail() { echo "$1"; exit 1; }
cat > "$out/over_budget.json" <<'EOF'
{ "relief": 1, "film": { "width": 40, "height": 30 }, "render": { "max_triangles": 1000 },
  "camera": { "from": [3, 3, 3], "to": [0, 0, 0] },
  "objects": [ { "name": "cube", "subdivision": { "scheme": "catmull-clark", "adaptive": false, "level": 6 },
    "mesh": { "positions": [[-1,-1,-1],[1,-1,-1],[1,1,-1],[-1,1,-1],[-1,-1,1],[1,-1,1],[1,1,1],[-1,1,1]],
              "faces": [[0,3,2,1],[4,5,6,7],[0,1,5,4],[2,3,7,6],[1,2,6,5],[0,4,7,3]] } } ] }
EOF
"$relief" render "$out/over_budget.json" -o "$out/whole.exr" --quiet 2> "$out/whole.log" && fail "the over-budget scene rendered"
grep -q "render.max_triangles" "$out/whole.log" || fail "the scene fails otherwise than at its budget: $(cat "$out/whole.log")"
for region in 0,0,41,30 1,2 0,0,10,10x; do
  "$relief" render "$out/over_budget.json" -o "$out/r.exr" --region "$region" --quiet 2> "$out/r.log"
  code=$?
  [ $code -eq 2 ] || fail "--region $region: exit $code, expected 2: $(cat "$out/r.log")"
  grep -q -- "--region $region: expected x0,y0,x1,y1 with 0 <= x0 < x1 <= 40" "$out/r.log" || fail "--region $region: $(cat "$out/r.log")"
done
"$relief" render "$out/over_budget.json" -o "$out/t.exr" --tile 3/2 --quiet 2> "$out/t.log"
[ $? -eq 2 ] && grep -q -- "--tile 3/2: expected K/N" "$out/t.log" || fail "--tile 3/2: $(cat "$out/t.log")"
echo "malformed --region and --tile refused before tessellation"
