#!/usr/bin/env bash
# The sanitizer stage of CI: builds Relief with clang, AddressSanitizer and UndefinedBehaviorSanitizer
# into build-sanitize/, runs the unit tests there (the image tests are left to the normal build: they
# test pictures, not memory), then fuzzes the scene, OBJ and glTF readers for FUZZ_SECONDS each (60)
# from the repository's own scenes and meshes as seed corpus. Any sanitizer report, crash or leak fails.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
packages=(clang-14 libfuzzer-14-dev libclang-rt-14-dev)
missing=()
for p in "${packages[@]}"; do dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq && $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DRELIEF_SANITIZE=ON -DRELIEF_FUZZ=ON >/dev/null
cmake --build build-sanitize -j"$(nproc)"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# Leaks inside TBB's and OpenImageIO's process-lifetime singletons are theirs, not Relief's.
export LSAN_OPTIONS=suppressions=$PWD/tests/fuzz/lsan.supp
(cd build-sanitize && ctest --output-on-failure -j"$(nproc)" -E '^(image|cli)\.')

seconds=${FUZZ_SECONDS:-60}
corpus=$(mktemp -d)
mkdir -p "$corpus/scene" "$corpus/obj" "$corpus/gltf"
find scenes tests/bad_inputs -name '*.json' -size -64k -exec cp {} "$corpus/scene/" \;
find scenes tests/bad_inputs -name '*.obj' -size -64k -exec cp {} "$corpus/obj/" \;
find scenes tests/bad_inputs \( -name '*.gltf' -o -name '*.glb' \) -size -256k -exec cp {} "$corpus/gltf/" \;
for target in scene obj gltf; do
  echo "fuzzing the $target reader for $seconds s"
  (cd scenes && ../build-sanitize/tests/fuzz/fuzz_$target -max_total_time="$seconds" -rss_limit_mb=4096 -print_final_stats=1 \
     "$corpus/$target" 2>&1 | tail -n 12)
done
rm -rf "$corpus"
echo "sanitizers and fuzzers: clean"
