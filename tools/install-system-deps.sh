#!/usr/bin/env bash
# Installs the Debian 12 packages the build needs (docs/design.md), only those still missing.
# apt-get runs through sudo when not root. Prints what it installs and how long it took.
set -euo pipefail

packages=(
  build-essential pkg-config python3-dev python3-venv
  libpcl-dev libeigen3-dev libopenni2-dev libfreenect-dev libfreenect-bin liborocos-kdl-dev liburdfdom-dev libkdl-parser-dev
  libgtest-dev clang-format
  python3-rospy python3-rosmaster python3-roslaunch python3-rosbag python3-rostopic python3-genpy
  python3-std-msgs python3-geometry-msgs python3-sensor-msgs python3-visualization-msgs
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "system packages: all ${#packages[@]} present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "error: not root and no sudo; install as root: apt-get install ${missing[*]}" >&2; exit 1; }
  sudo="sudo"
fi
echo "system packages: installing ${missing[*]}"
start=$(date +%s)
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -q
$sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "system packages: installed in $(( $(date +%s) - start )) s"
