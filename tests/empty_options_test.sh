#!/usr/bin/env bash
# An option given an empty value is an error, not the option left out: `--region ""` rendered the whole
# image, `--frames ""` the scene unanimated, `--png ""` no preview, `diff ""` read an empty image.
# Each must exit non-zero with a message naming the option, and write no output.
# Usage: empty_options_test.sh RELIEF OUT_DIR
set -eu
relief=$1 out=$2/empty_options
rm -rf "$out" && mkdir -p "$out"
cd "$(dirname "$0")/.."
scene=scenes/tests/materials.json
expect_refusal() {  # message, then the arguments
  local message=$1
  shift
  if "$relief" "$@" >"$out/log" 2>&1; then echo "accepted: $*"; exit 1; fi
  grep -qF -- "$message" "$out/log" || { echo "'$*' said:"; cat "$out/log"; echo "expected: $message"; exit 1; }
  [ ! -f "$out/out.exr" ] || { echo "a refused run wrote its output: $*"; exit 1; }
}
for option in --region --tile --frames --png; do
  expect_refusal "$option: must not be empty" render $scene -o "$out/out.exr" --spp 1 --quiet "$option" ""
done
expect_refusal "--object: must not be empty" bake-normal scenes/default.json -o "$out/out.exr" --object ""
expect_refusal "--filter: must not be empty" regress reference_images/suite.json --filter ""
expect_refusal "--output: must not be empty" compare $scene -o "" --spp 1
expect_refusal "an image path is empty" diff "" reference_images/materials.exr
echo "empty option values refused"
