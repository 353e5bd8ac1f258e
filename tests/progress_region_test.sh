#!/usr/bin/env bash
# The progress of part of an image (--tile K/N, --region) counts that part's tiles alone: it counted
# every tile of the image and advanced past the ones outside at once, so `--tile 0/2` printed 50%
# almost at the start and "stopped at 79%" when 7 of its 12 tiles were done. Interrupted part-way,
# no line may claim more than the tiles rendered, and "stopped at" is their share.
# Usage: progress_region_test.sh RELIEF OUT_DIR
set -u
relief=$1 out=$2/progress_region
rm -rf "$out" && mkdir -p "$out"
cd "$(dirname "$0")/.."
fail() { echo "$1"; cat "$log"; exit 1; }
for part in "--tile 0/2" "--tile 1/2" "--region 8,8,72,40"; do
  log=$out/log
  # 96 x 64 pixels: 6 x 4 tiles of 16, 12 in either band and 15 (5 x 3, cut) in the region.
  "$relief" render scenes/default.json --width 96 --height 64 --spp 3000 --threads 2 $part -o "$out/part.exr" 2> "$log" &
  pid=$!
  # Once a tile is done the SIGINT handler is there (a background job's SIGINT is ignored until then).
  for _ in $(seq 1200); do grep -q "^rendering: " "$log" && break; sleep 0.1; done
  sleep 0.5
  kill -INT $pid
  wait $pid
  code=$?
  [ "$code" -eq 130 ] || fail "$part: exit $code, expected 130 (interrupted)"
  counts=$(sed -n 's/^relief: interrupted: .* (\([0-9]*\) of \([0-9]*\) tiles.*/\1 \2/p' "$log")
  read -r done of <<< "$counts"
  [ -n "$of" ] || fail "$part: no 'interrupted: ... (N of M tiles' line"
  case "$part" in --tile*) want=12 ;; *) want=15 ;; esac
  [ "$of" -eq "$want" ] || fail "$part: $of tiles in the part, expected $want"
  share=$((100 * done / of))
  stopped=$(sed -n 's/^rendering: stopped at \([0-9]*\)% .*/\1/p' "$log")
  [ "$stopped" = "$share" ] || fail "$part: stopped at ${stopped:-?}% with $done of $of tiles rendered ($share%)"
  for shown in $(sed -n 's/^rendering: \([0-9]*\)% .*/\1/p' "$log"); do
    [ "$shown" -le "$share" ] || fail "$part: the progress said $shown% with $done of $of tiles rendered ($share%)"
  done
done
echo "the progress of --tile and --region counts their own tiles"
