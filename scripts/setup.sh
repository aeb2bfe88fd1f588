#!/usr/bin/env bash
# Installs exactly the Debian packages hypotrack needs to build, test and run. Idempotent; run as root.
set -euo pipefail
packages=(
  build-essential cmake ninja-build ccache git
  libglm-dev libembree-dev libtbb-dev libopencv-dev
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers glslang-tools
  libcli11-dev nlohmann-json3-dev libyaml-cpp-dev libfmt-dev libxxhash-dev
  libavformat-dev libavcodec-dev libavutil-dev   # io/frames.cpp: which frames FFmpeg decoded with errors
  xxhash                                # xxhsum: the reference the XXH3-128 test checks against
  libgtest-dev libgmock-dev libbenchmark-dev
  slurmctld slurmd slurm-client munge   # the batch test runs a real local Slurm (scripts/slurm-local.sh)
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  echo "setup: need root to install: ${missing[*]}" >&2
  exit 1
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"
