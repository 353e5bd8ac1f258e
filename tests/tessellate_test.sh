#!/usr/bin/env bash
# `relief tessellate` writes an OBJ that any mesh tool reads as the renderer traces it: each face's
# v, vt and vn indices inside its own object's (an object without normals or UVs before one with them
# shifted them past the file's last vt/vn), a mirrored object's faces wound as their normals point,
# no NaN normal from an input's `vn 0 0 0`; Embree subdivision objects are written (as OpenSubdiv's
# tessellation) and curves, which are not triangles, are named in a warning rather than left as
# empty groups. Usage: tessellate_test.sh RELIEF OUT_DIR
set -u
relief=$1
root="$(cd "$(dirname "$0")/.." && pwd)"
work=$(mktemp -d "$2/tessellate_test.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cat > "$work/tri.obj" <<'OBJ'
v 0 0 0
v 1 0 0
v 0 1 0
vt 0 0
vt 1 0
vt 0 1
vn 0 0 1
vn 0 0 1
vn 0 0 1
f 1/1/1 2/2/2 3/3/3
OBJ
awk '/^vn/ && !done { print "vn 0 0 0"; done = 1; next } { print }' "$work/tri.obj" > "$work/zero.obj"  # one corner without a normal
cat > "$work/scene.json" <<'JSON'
{ "relief": 1, "film": { "width": 32, "height": 24 },
  "camera": { "from": [0, 0, 5], "to": [0, 0, 0], "up": [0, 1, 0], "yfov": 40 },
  "objects": [
    { "name": "ground", "mesh": { "positions": [[-6, -1, 6], [6, -1, 6], [6, -1, -6], [-6, -1, -6]], "faces": [[0, 1, 2, 3]] } },
    { "name": "tri", "mesh": "tri.obj" },
    { "name": "mirrored", "mesh": "tri.obj", "transform": { "scale": [-1, 1, 1] } },
    { "name": "zero", "mesh": "zero.obj", "transform": { "translate": [0, 0, 1] } } ] }
JSON
# Every face index within its own object's vertices, UVs and normals; with "wound", faces agree with
# their normals too (not on shapes with poles, whose tiny triangles there may not).
check_obj() {
  awk -v wound="${2:-}" '
    function within(i, start, count, what) { if (i <= start || i > count) { print "face " NR ": " what " index " i " outside " start + 1 ".." count; bad = 1 } }
    /^o / { object = substr($0, 3); v0 = nv; vt0 = nvt; vn0 = nvn; next }
    /^v /  { ++nv; x[nv] = $2; y[nv] = $3; z[nv] = $4; next }
    /^vt / { ++nvt; next }
    /^vn / { ++nvn; nx[nvn] = $2; ny[nvn] = $3; nz[nvn] = $4; if ($0 ~ /nan|inf/) { print "line " NR ": " $0; bad = 1 } next }
    /^f / {
      for (k = 2; k <= 4; ++k) {
        n = split($k, idx, "/")
        vi[k] = idx[1]; within(idx[1], v0, nv, "v")
        if (n >= 2 && idx[2] != "") within(idx[2], vt0, nvt, "vt")
        if (n >= 3) { ni[k] = idx[3]; within(idx[3], vn0, nvn, "vn") } else ni[k] = 0
      }
      if (wound && ni[2] > 0) {
        ax = x[vi[3]] - x[vi[2]]; ay = y[vi[3]] - y[vi[2]]; az = z[vi[3]] - z[vi[2]]
        bx = x[vi[4]] - x[vi[2]]; by = y[vi[4]] - y[vi[2]]; bz = z[vi[4]] - z[vi[2]]
        cx = ay * bz - az * by; cy = az * bx - ax * bz; cz = ax * by - ay * bx
        for (k = 2; k <= 4; ++k)
          if (cx * nx[ni[k]] + cy * ny[ni[k]] + cz * nz[ni[k]] <= 0) { print "face " NR " of " object ": wound against its vn " ni[k]; bad = 1 }
      }
      ++faces
    }
    END { if (!faces) { print "no faces"; bad = 1 } exit bad }' "$1"
}
"$relief" tessellate "$work/scene.json" -o "$work/scene.obj" 2>"$work/scene.log" || { cat "$work/scene.log"; fail "tessellate exited $?"; }
check_obj "$work/scene.obj" wound || { cat "$work/scene.obj"; fail "the OBJ's faces are wrong"; }
grep -q "1 vertex normal(s) of zero length" "$work/scene.log" || { cat "$work/scene.log"; fail "no warning about the zero normal"; }
grep -q "wrote .*scene.obj: 4 objects, 5 triangles" "$work/scene.log" || { cat "$work/scene.log"; fail "the summary"; }
# Embree's subdivision objects: written, from OpenSubdiv, and said so; the summary counts them.
cd "$root"
"$relief" tessellate scenes/tests/subdiv_creases.json --subdivision embree --width 64 --height 48 -o "$work/embree.obj" \
  2>"$work/embree.log" || { cat "$work/embree.log"; fail "tessellate --subdivision embree exited $?"; }
grep -q "Embree's subdivision geometry (--subdivision embree) is diced while tracing and has no mesh to write: the OBJ holds their OpenSubdiv tessellation" \
  "$work/embree.log" || { cat "$work/embree.log"; fail "no warning for the Embree objects"; }
"$relief" tessellate scenes/tests/subdiv_creases.json --width 64 --height 48 -o "$work/osd.obj" --quiet || fail "tessellate (osd)"
cmp -s "$work/embree.obj" "$work/osd.obj" || fail "the Embree objects were not written as OpenSubdiv tessellates them"
triangles=$(grep -c '^f ' "$work/embree.obj")
grep -q "objects, $triangles triangles" "$work/embree.log" || { cat "$work/embree.log"; fail "the summary does not count the $triangles triangles written"; }
# Curves are not triangles: a warning names them, and they get no empty group.
"$relief" tessellate scenes/tests/shapes.json --width 32 --height 24 -o "$work/shapes.obj" 2>"$work/shapes.log" ||
  { cat "$work/shapes.log"; fail "tessellate shapes.json exited $?"; }
grep -q "object(s) 'curls': B-spline curves, traced as Embree's round curves, are not triangles: not written" "$work/shapes.log" ||
  { cat "$work/shapes.log"; fail "no warning naming the curves"; }
grep -q '^o curls$' "$work/shapes.obj" && fail "an empty group for the curves"
check_obj "$work/shapes.obj" || fail "shapes.obj's faces are wrong"
echo "indices within their objects, mirrored faces wound as their normals, no NaN normal, Embree objects and curves accounted for"
