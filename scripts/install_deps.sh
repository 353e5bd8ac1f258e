#!/usr/bin/env bash
# Installs Relief's build and test dependencies from Debian 12 packages.
# Idempotent: does nothing (and prints nothing) when every package is already present.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libembree-dev libosd-dev libopenimageio-dev openimageio-tools libopenexr-dev
  libtinygltf-dev nlohmann-json3-dev libtinyobjloader-dev libglm-dev libtbb-dev
  libcli11-dev libgtest-dev fonts-dejavu-core
  jq  # tests/info_consistency_test.sh reads info --json
  slurm-wlm munge  # the Slurm farm test (tests/slurm_test.sh) runs a one-node cluster
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install_deps: installing ${missing[*]}" >&2
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
