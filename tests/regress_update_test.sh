#!/usr/bin/env bash
# `regress --update` and shared references. Several cases may compare against one reference file
# (other channels, other metrics, a render override, a patch, a mutation); --update rendered it once
# per case, so the last case won: a patched or Embree render became the reference of the plain case,
# which then failed, and the mutation was no longer caught. Now each file is rendered once, from the
# case that defines it (no patch, not a mutation, no render override the file's other unpatched cases
# lack); plain cases that disagree on how to make it, or a file only patched cases use, are refused
# (exit 2, nothing written). References another renderer made (reference_images/peer/) are never
# replaced. And a case failing only on a secondary check (mean_within, hardfail) says why on its line.
# Tiny scenes, a few spp: a few seconds. Usage: regress_update_test.sh RELIEF OUT_DIR
set -u
relief=$1 out=$2/regress_update
rm -rf "$out" && mkdir -p "$out"
root="$(cd "$(dirname "$0")/.." && pwd)"
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
meta() { oiiotool --info -v "$1" | sed -n "s/^ *relief:$2: \"\(.*\)\"$/\1/p"; }  # FILE KEY: the EXR's relief:KEY
# refused LOG MESSAGE ARGS...: regress exits 2 and says MESSAGE (an extended regular expression).
refused() {
  local log=$out/$1 message=$2
  shift 2
  "$relief" regress "$@" > "$log" 2>&1
  local code=$?
  [ $code -eq 2 ] || { fail "$*: exit $code, expected 2: $(cat "$log")"; return 1; }
  grep -Eq "$message" "$log" || { fail "$*: expected /$message/, got: $(cat "$log")"; return 1; }
}
cat > "$out/plane.json" <<'JSON'
{ "relief": 1, "camera": { "from": [0, 0, 5], "to": [0, 0, 0], "up": [0, 1, 0], "yfov": 30 },
  "film": { "width": 16, "height": 12 }, "render": { "spp": 4, "max_bounces": 1 },
  "materials": { "m": { "type": "diffuse", "base_color": [0.25, 0.5, 0.75] } },
  "objects": [ { "name": "wall", "material": "m",
                 "mesh": { "positions": [[-10, -10, 0], [10, -10, 0], [10, 10, 0], [-10, 10, 0]], "faces": [[0, 1, 2, 3]] } } ],
  "lights": [ { "type": "directional", "direction": [0, 0, -1], "irradiance": [3.14159265, 3.14159265, 3.14159265] } ] }
JSON
darker='"patch": { "materials": { "m": { "base_color": [0.1, 0.5, 0.75] } } }'
rmse='"compare": { "metric": "rmse", "fail": 0.001 }'
# suite NAME CASES: a suite beside plane.json; each case is "name", "reference", then its own keys.
suite() {
  local name=$1 cases="" sep=""
  shift
  for c in "$@"; do
    local n=${c%%|*} rest=${c#*|}
    local ref=${rest%%|*} keys=${rest#*|}
    cases+="$sep{ \"name\": \"$n\", \"scene\": \"plane.json\", \"reference\": \"$ref\", \"spp\": 4, $keys }"
    sep=", "
  done
  printf '{ "relief_suite": 1, "cases": [ %s ] }\n' "$cases" > "$out/$name.json"
}

# 1. One file, many cases: the plain case defines it (its reference_spp 4), the others are compared.
suite shared \
  "same|shared.exr|\"reference_spp\": 4, $rmse" \
  "same_idiff|shared.exr|\"reference_spp\": 4, \"compare\": { \"metric\": \"idiff\", \"fail\": 0.01, \"failpercent\": 1 }" \
  "bumped|shared.exr|\"render\": { \"detail\": \"bump\" }, $rmse" \
  "darker_mut|shared.exr|\"expect\": \"fail\", $darker, $rmse" \
  "near|shared.exr|\"patch\": { \"materials\": { \"m\": { \"base_color\": [0.25, 0.5, 0.74] } } }, \"compare\": { \"metric\": \"rmse\", \"fail\": 0.02 }"
if "$relief" regress "$out/shared.json" --update > "$out/shared_update.log" 2>&1; then
  [ "$(grep -c '^updated' "$out/shared_update.log")" = 1 ] || fail "shared.exr: not rendered once: $(cat "$out/shared_update.log")"
  grep -Eq "^updated same .*shared\.exr.*also the reference of 'same_idiff', 'bumped', 'darker_mut', 'near'" "$out/shared_update.log" ||
    fail "shared.exr: the update line does not name its case and the others: $(cat "$out/shared_update.log")"
  [ "$(meta "$out/shared.exr" case)" = same ] || fail "shared.exr was rendered from case '$(meta "$out/shared.exr" case)', not 'same'"
  [ "$(meta "$out/shared.exr" spp)" = 4 ] || fail "shared.exr has $(meta "$out/shared.exr" spp) spp, not same's reference_spp 4"
  # What --update records, as before: version, scene, spp, seeds, date.
  [ -n "$(meta "$out/shared.exr" version)" ] && [ "$(meta "$out/shared.exr" scene)" = plane.json ] &&
    [ "$(meta "$out/shared.exr" seeds)" = 1000 ] && [ -n "$(meta "$out/shared.exr" date)" ] ||
    fail "shared.exr: provenance lost: $(oiiotool --info -v "$out/shared.exr" | grep relief:)"
  "$relief" regress "$out/shared.json" > "$out/shared_run.log" 2>&1 ||
    fail "the suite fails against its updated reference: $(cat "$out/shared_run.log")"
  # A selected case that does not define its file remakes the file from the case that does.
  "$relief" regress "$out/shared.json" --update --filter '^near$' > "$out/near_update.log" 2>&1 &&
    grep -Eq '^updated same ' "$out/near_update.log" && [ "$(meta "$out/shared.exr" case)" = same ] ||
    fail "--filter ^near$ --update: $(cat "$out/near_update.log"); shared.exr from '$(meta "$out/shared.exr" case)'"
else
  fail "--update of the shared suite: $(cat "$out/shared_update.log")"
fi

# 2. Plain cases that disagree on how their file is made: refused, naming them; nothing written.
suite spp_disagree "a|agree.exr|\"reference_spp\": 4, $rmse" "b|agree.exr|\"reference_spp\": 8, $rmse"
refused spp_disagree.log "agree\.exr: cases 'a' and 'b' .*reference_spp 4 vs 8" "$out/spp_disagree.json" --update
suite metric_disagree "z|kind.exr|\"reference_spp\": 64, \"compare\": { \"metric\": \"ztest\" }" "r|kind.exr|\"reference_spp\": 64, $rmse"
refused metric_disagree.log "kind\.exr: cases 'z' and 'r' .*z-test" "$out/metric_disagree.json" --update
suite render_disagree "bump|modes.exr|\"render\": { \"detail\": \"bump\" }, $rmse" "normal|modes.exr|\"render\": { \"detail\": \"normal\" }, $rmse"
refused render_disagree.log "modes\.exr.*'bump'.*'normal'" "$out/render_disagree.json" --update
for f in agree kind modes; do [ ! -e "$out/$f.exr" ] || fail "$f.exr was written by a refused --update"; done

# 3. A file that only patched cases and mutations use: no case says what it is, so it is not guessed.
suite patched_only "p|patched.exr|$darker, $rmse" "q|patched.exr|\"expect\": \"fail\", $darker, $rmse"
refused patched_only.log "patched\.exr.*'p', 'q'" "$out/patched_only.json" --update
[ ! -e "$out/patched.exr" ] || fail "patched.exr was written from a patched case"

# 4. Another renderer's reference (no relief:version in its metadata), or a peer-tier case's: never replaced.
oiiotool --pattern constant:color=0.5,0.5,0.5 16x12 3 -d float -o "$out/other.exr"
other=$(md5sum < "$out/other.exr")
suite foreign "mine|other.exr|$rmse"
refused foreign.log "other\.exr.* not made by Relief" "$out/foreign.json" --update
[ "$(md5sum < "$out/other.exr")" = "$other" ] || fail "other.exr, another renderer's image, was replaced"
suite peer_tier "cycles|cycles.exr|\"tiers\": [\"peer\"], $rmse"
refused peer_tier.log "cycles\.exr.*'cycles'.*tier peer" "$out/peer_tier.json" --update --tier peer
[ ! -e "$out/cycles.exr" ] || fail "cycles.exr, a peer case's reference, was made by Relief"
# The project's peer suite (Cycles and Mitsuba), on a copy: refused at once, every image as it was.
mkdir -p "$out/tree/reference_images" && cp -r "$root/reference_images/peer" "$out/tree/reference_images/" && ln -s "$root/scenes" "$out/tree/scenes"
peer_sums() { (cd "$out/tree/reference_images/peer" && find . -name '*.exr' | sort | xargs md5sum); }
before=$(peer_sums)
for tier in quick peer; do
  timeout 60 "$relief" regress "$out/tree/reference_images/peer" --update --tier $tier > "$out/peer_$tier.log" 2>&1
  code=$?
  [ $code -eq 2 ] && grep -q "not made by Relief\|tier peer" "$out/peer_$tier.log" ||
    fail "regress reference_images/peer --update --tier $tier: exit $code: $(head -c 600 "$out/peer_$tier.log")"
done
[ "$(peer_sums)" = "$before" ] || fail "--update replaced a Cycles or Mitsuba reference"

# 5. A case failing on a secondary check only (its metric under the threshold) says so on its line.
suite secondary "plain|mean_ref.exr|\"reference_spp\": 4, $rmse" \
  "dim|mean_ref.exr|$darker, \"compare\": { \"metric\": \"rmse\", \"fail\": 1, \"mean_within\": 0.01 }" \
  "one_pixel|mean_ref.exr|$darker, \"compare\": { \"metric\": \"idiff\", \"fail\": 1, \"failpercent\": 50, \"hardfail\": 0.01 }"
"$relief" regress "$out/secondary.json" --update --filter '^plain$' --quiet > "$out/secondary_update.log" 2>&1 ||
  fail "--update of mean_ref.exr: $(cat "$out/secondary_update.log")"
"$relief" regress "$out/secondary.json" > "$out/secondary.log" 2>&1
code=$?
[ $code -eq 1 ] || fail "secondary checks: exit $code, expected 1: $(cat "$out/secondary.log")"
grep -Eq '^dim .*FAIL.*image mean .* vs .*allowed 1%' "$out/secondary.log" ||
  fail "a case failing on mean_within does not say so: $(grep '^dim' "$out/secondary.log")"
grep -Eq '^one_pixel .*FAIL.*hardfail 0\.01' "$out/secondary.log" ||
  fail "a case failing on hardfail does not say so: $(grep '^one_pixel' "$out/secondary.log")"

[ $failures -eq 0 ] || { echo "$failures checks failed"; exit 1; }
echo "--update renders a shared reference once, from its plain case; refuses disagreeing plain cases, patched-only" \
  "references and other renderers' images; a case failing on mean_within or hardfail says why"
