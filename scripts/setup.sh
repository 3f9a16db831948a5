#!/usr/bin/env bash
# Installs what srrt needs and is missing: a Vulkan loader, Mesa's software Vulkan (lavapipe)
# when no Vulkan driver is installed at all, Embree 3 for the reference renderer (the default
# `embree` feature), a C++ compiler (nv-flip and Embree's bindings build C++), and a virtual X
# server (xvfb) with the X libraries the viewer opens, for the windowed test; on Debian,
# SwiftShader (Google's CPU Vulkan, the suite's second Vulkan implementation: its driver and
# manifest come in chromium-common, /usr/lib/chromium/vk_swiftshader_icd.json) and Chromium
# itself with Node.js for the browser test; then checks that Rust is new enough for the crate
# (`rust-version` in Cargo.toml) and adds the WebAssembly target the browser build needs.
# Debian/Ubuntu: packages are looked up with dpkg-query; apt-get runs only when something is
# missing, as root or through sudo, and when it cannot, the exact command is printed. macOS: the
# `brew install` line is printed instead.
set -euo pipefail
cd "$(dirname "$0")/.."

say() { echo "setup: $*"; }
rust_version=$(sed -n 's/^rust-version *= *"\(.*\)"/\1/p' Cargo.toml)

check_rust() {
    command -v cargo >/dev/null && command -v rustc >/dev/null ||
        { say "cargo not found; install Rust ${rust_version} or newer (https://rustup.rs)" >&2; exit 1; }
    local have
    have=$(rustc --version | awk '{print $2}')
    if [ "$(printf '%s\n%s\n' "$rust_version" "$have" | sort -V | head -n 1)" != "$rust_version" ]; then
        say "rustc $have is older than the $rust_version the dependencies need: rustup update" >&2
        exit 1
    fi
}

if [ "$(uname -s)" = Darwin ]; then
    say "on macOS install with Homebrew what is missing of: brew install vulkan-loader molten-vk embree"
    say "(Homebrew's Embree is version 4: build with --no-default-features --features embree4)"
    check_rust
    say "ok"
    exit 0
fi

installed() { [ "$(dpkg-query -W -f='${db:Status-Status}' "$1" 2>/dev/null)" = installed ]; }

if ! command -v dpkg-query >/dev/null; then
    say "not a Debian/Ubuntu system: install a Vulkan loader and driver, Embree 3 (or build with" \
        "--no-default-features), a C++ compiler, and for the viewer's test xvfb; checking Rust only"
    check_rust
    say "ok"
    exit 0
fi

need=()
installed libvulkan1 || need+=(libvulkan1)
# Any Vulkan driver will do (a GPU's own, or lavapipe); lavapipe only when there is none.
icds=$(ls /usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json /usr/local/share/vulkan/icd.d/*.json 2>/dev/null || true)
[ -n "$icds" ] || need+=(mesa-vulkan-drivers)
installed libembree-dev || need+=(libembree-dev)
command -v c++ >/dev/null || command -v g++ >/dev/null || need+=(g++)
command -v xvfb-run >/dev/null || need+=(xvfb xauth)
installed libxkbcommon-x11-0 || need+=(libxkbcommon-x11-0)
installed libxcursor1 || need+=(libxcursor1)
# Ubuntu has no chromium outside its snap: there tests/devices.rs skips SwiftShader and
# tests/browser.rs the browser. Debian's chromium brings chromium-common (SwiftShader) and
# WebGPU headless for the browser test, which Node.js drives (puppeteer-core from npm).
if grep -qs '^ID=debian' /etc/os-release; then
    installed chromium || need+=(chromium)
    command -v npm >/dev/null || need+=(nodejs npm)
fi

install() {
    [ $# -gt 0 ] || return 0
    local line="apt-get install -y --no-install-recommends $*" run
    say "installing $*"
    if [ "$(id -u)" -eq 0 ]; then
        run=()
    elif command -v sudo >/dev/null; then
        run=(sudo)
    else
        say "missing $* and not root (no sudo): run as root: apt-get update && $line" >&2
        exit 1
    fi
    export DEBIAN_FRONTEND=noninteractive
    if ! { "${run[@]}" apt-get update -qq && "${run[@]}" apt-get install -y -qq --no-install-recommends "$@" >/dev/null; }; then
        say "could not install; run: ${run[*]:+${run[*]} }apt-get update && ${run[*]:+${run[*]} }$line" >&2
        exit 1
    fi
}
install "${need[@]}"
# Debian 13 and Ubuntu 24.04 ship Embree 4 as libembree-dev: the `embree4` feature, whose
# bindings are generated with libclang (scripts/embree-features.sh picks the features).
if [ "$(./scripts/embree-features.sh)" != "" ]; then
    installed libclang-dev || install libclang-dev
    say "this system's Embree is version 4: build with $(./scripts/embree-features.sh) (scripts/test.sh does)"
fi
check_rust
if command -v rustup >/dev/null && ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
    say "adding the Rust target wasm32-unknown-unknown (the browser build, web/)"
    rustup target add wasm32-unknown-unknown
fi
say "ok"
