#!/usr/bin/env bash
# Installs the Debian 12 packages imsynth needs, only those missing (idempotent), then prints
# the Vulkan devices it finds. Run as root (or with sudo available).
set -euo pipefail

packages=(
  mesa-vulkan-drivers   # lavapipe, the CPU Vulkan driver used in CI
  libvulkan1 libvulkan-dev
  vulkan-validationlayers
  vulkan-tools          # vulkaninfo
  libshaderc-dev glslang-dev spirv-tools glslc   # shaderc (static) for build-time GLSL -> SPIR-V
  openexr               # exrinfo/exrheader, to check our EXR files independently
  pkg-config
  xvfb                  # imsynth view's tests: a virtual X display (its -fbdir screen dump is the screenshot)
  libx11-6 libx11-xcb1 libxkbcommon-x11-0 libxcursor1 libxrandr2 libxi6   # loaded at run time by winit (X11)
  python3-opencv python3-numpy   # OpenCV 4.6 oracle of tests/tests/image_opencv.rs (tests/oracles/opencv_ops.py)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all packages present"
fi

if command -v vulkaninfo >/dev/null; then
  echo "setup: Vulkan devices:"
  vulkaninfo --summary 2>/dev/null | grep -E 'deviceName|driverName|driverInfo|apiVersion' | sed 's/^/  /' || true
fi
