#!/usr/bin/env bash
# Writing to a full disk (a 64 KiB tmpfs, filled), or to a read-only texture cache: every output fails with a message naming the file
# the user gave, a non-zero exit, and nothing left behind, neither a cut-off file nor a temporary.
# When only the --png preview fails, the render's EXR is kept and the message says where it is.
# Needs root to mount the tmpfs; skipped (exit 77) where that is not allowed.
# Usage: full_disk_test.sh RELIEF OUT_DIR
set -u
relief=$1 out=$2
cd "$(dirname "$0")/.."
disk=$(mktemp -d)
mount -t tmpfs -o size=64k tmpfs "$disk" 2>/dev/null || { rmdir "$disk"; echo "cannot mount a tmpfs here: skipped"; exit 77; }
trap 'umount "$disk"; rmdir "$disk"' EXIT
dd if=/dev/zero of="$disk/fill" bs=4k 2>/dev/null  # fills it: dd stops when the disk is full
fail() { echo "FAIL: $*"; exit 1; }
left_behind() { ls -A "$disk" | grep -v '^fill$'; }
small=(--spp 1 --width 32 --height 32 --quiet)

# The render itself on the full disk.
message=$("$relief" render scenes/tests/materials.json -o "$disk/render.exr" "${small[@]}" 2>&1) && fail "render exited 0"
echo "$message"
echo "$message" | grep -q "$disk/render.exr: write failed" || fail "message does not name render.exr"
echo "$message" | grep -q '\.tmp' && fail "message names the temporary file"
[ -z "$(left_behind)" ] || fail "left behind: $(left_behind)"

# Only the preview on the full disk: the EXR is kept, and the message says so.
rm -f "$out/full_disk.exr"
message=$("$relief" render scenes/tests/materials.json -o "$out/full_disk.exr" --png "$disk/preview.png" "${small[@]}" 2>&1) &&
  fail "render --png exited 0"
echo "$message"
echo "$message" | grep -q "$disk/preview.png: write failed: the PNG does not read back whole" || fail "message does not name preview.png"
echo "$message" | grep -q "the render itself is written to $out/full_disk.exr" || fail "message does not say where the render is"
[ -f "$out/full_disk.exr" ] || fail "the render's EXR is gone"
[ -z "$(left_behind)" ] || fail "left behind: $(left_behind)"

# A baked normal map (PNG: OpenImageIO's PNG writer does not report the failed write itself).
message=$("$relief" bake-normal scenes/showcase/wall.json -o "$disk/normal.png" --resolution 64 --quiet 2>&1) && fail "bake-normal exited 0"
echo "$message"
echo "$message" | grep -q "$disk/normal.png: write failed" || fail "bake-normal's message does not name normal.png"
[ -z "$(left_behind)" ] || fail "left behind: $(left_behind)"
# A preview named .Png: read back as a .png is (the check matched only .png and .PNG, and a cut-off
# PNG exited 0).
message=$("$relief" render scenes/tests/materials.json -o "$out/full_disk_case.exr" --png "$disk/preview.Png" "${small[@]}" 2>&1) &&
  fail "render --png .Png exited 0"
echo "$message" | grep -q "$disk/preview.Png: write failed: the PNG does not read back whole" || fail "--png .Png: $message"
[ -z "$(left_behind)" ] || fail "left behind: $(left_behind)"
# tessellate says why (the system's reason).
message=$("$relief" tessellate scenes/tests/materials.json -o "$disk/mesh.obj" --quiet 2>&1) && fail "tessellate exited 0"
echo "$message"
echo "$message" | grep -q "$disk/mesh.obj: write failed: No space left on device" || fail "tessellate's message: $message"
[ -z "$(left_behind)" ] || fail "left behind: $(left_behind)"
# compare names its outputs as the user will find them (not its staging folder), and leaves no
# folder of its own making behind.
message=$("$relief" compare scenes/tests/materials.json -o "$disk/compare" --spp 1 --width 16 --height 16 --modes none,bump --quiet 2>&1) &&
  fail "compare exited 0"
echo "$message"
echo "$message" | grep -q "$disk/compare/none.exr: write failed" || fail "compare's message: $message"
echo "$message" | grep -q '\.compare\.tmp' && fail "compare's message names its staging folder"
[ -z "$(left_behind)" ] || fail "left behind: $(left_behind)"
# Standard output on the full disk (printf's buffer reached the file at exit, unchecked), and a JSON report.
"$relief" info scenes/tests/materials.json > "$disk/info.txt" 2>"$out/full_disk_info.log" && fail "info > full disk exited 0"
grep -q "cannot write to standard output: No space left on device" "$out/full_disk_info.log" || fail "info: $(cat "$out/full_disk_info.log")"
rm -f "$disk/info.txt"
message=$("$relief" bench scenes/tests/materials.json --spp 1 --repeat 1 --min-seconds 0 --threads 1 --json "$disk/bench.json" 2>&1) &&
  fail "bench --json exited 0"
echo "$message" | grep -q "$disk/bench.json: write failed" || fail "bench's message: $message"
[ -z "$(left_behind)" ] || fail "left behind: $(left_behind)"
# The texture cache on the full disk: libtiff's lines about a temporary file became "the disk is full".
message=$(RELIEF_TEXTURE_CACHE="$disk" "$relief" render scenes/showcase/wall.json -o "$out/full_disk_cache.exr" "${small[@]}" 2>&1) &&
  fail "render with the cache on a full disk exited 0"
echo "$message"
echo "$message" | grep -q "cannot make a MIP-mapped texture in $disk: the disk is full" || fail "the cache's message: $message"
[ -z "$(left_behind)" ] || fail "left behind: $(left_behind)"
# A read-only texture cache (a farm's shared one) serves the copies it holds; one it lacks cannot be
# made, and the message says why. A RELIEF_TEXTURE_CACHE that is a file is an error, not ignored.
filled=$(mktemp -d) readonly_view=$(mktemp -d)
RELIEF_TEXTURE_CACHE="$filled" "$relief" render scenes/showcase/wall.json -o "$out/cache_fill.exr" "${small[@]}" || fail "filling the cache"
mount --bind "$filled" "$readonly_view" && mount -o remount,bind,ro "$readonly_view" || fail "cannot make a read-only view"
RELIEF_TEXTURE_CACHE="$readonly_view" "$relief" render scenes/showcase/wall.json -o "$out/cache_ro.exr" "${small[@]}" ||
  { umount "$readonly_view"; fail "a read-only cache holding the copies did not serve them"; }
message=$(RELIEF_TEXTURE_CACHE="$readonly_view" "$relief" render scenes/default.json -o "$out/cache_ro2.exr" "${small[@]}" 2>&1)
status=$?
umount "$readonly_view"
rm -rf "$filled" "$readonly_view"
[ $status -ne 0 ] || fail "a copy was made in a read-only cache?"
echo "$message" | grep -q "the folder is read-only" || fail "the read-only cache's message: $message"
message=$(RELIEF_TEXTURE_CACHE="$out/full_disk_info.log" "$relief" render scenes/showcase/wall.json -o "$out/cache_file.exr" "${small[@]}" 2>&1) &&
  fail "a cache that is a file was accepted"
echo "$message" | grep -q "RELIEF_TEXTURE_CACHE names this folder for the texture cache, but it is not a folder" || fail "$message"
echo "every write to the full disk failed cleanly"
