#!/usr/bin/env bash
# Installs what srrt needs and is missing: a Vulkan loader, Mesa's software Vulkan (lavapipe)
# when no Vulkan driver is installed at all, Embree 3 for the reference renderer, and a virtual
# X server (xvfb) with the X libraries the viewer opens, for the windowed test.
# Debian/Ubuntu; run as root or with sudo.
set -euo pipefail

need=()
ldconfig -p 2>/dev/null | grep 'libvulkan\.so\.1' >/dev/null || need+=(libvulkan1)
icds=$(ls /usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json /usr/local/share/vulkan/icd.d/*.json 2>/dev/null || true)
[ -n "$icds" ] || need+=(mesa-vulkan-drivers)
# Embree 3, for the reference renderer (linked at build time). (grep reads all of its input:
# with -q it could stop early, and under pipefail the SIGPIPE would read as "missing".)
ldconfig -p 2>/dev/null | grep 'libembree3\.so' >/dev/null || need+=(libembree-dev)
# The viewer (winit loads these at run time) and its test under a virtual X server.
command -v xvfb-run >/dev/null || need+=(xvfb xauth)
ldconfig -p 2>/dev/null | grep 'libxkbcommon-x11\.so\.0' >/dev/null || need+=(libxkbcommon-x11-0)
ldconfig -p 2>/dev/null | grep 'libXcursor\.so\.1' >/dev/null || need+=(libxcursor1)

if [ ${#need[@]} -gt 0 ]; then
    echo "setup: installing ${need[*]}"
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    export DEBIAN_FRONTEND=noninteractive
    $sudo apt-get update -qq
    $sudo apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi
command -v cargo >/dev/null || { echo "setup: cargo not found; install Rust (https://rustup.rs)" >&2; exit 1; }
echo "setup: ok"
