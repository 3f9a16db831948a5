#!/usr/bin/env bash
# The test command of README.md: setup, formatting, lints, the build without Embree, then every
# test (on lavapipe when there is no GPU). Tests that need ../shared/scenes skip, saying so, when
# it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"
cargo fmt --all --check
# The features of this system's Embree (empty: Embree 3, the default).
read -r -a features <<<"$(./scripts/embree-features.sh)"
cargo clippy --all-targets --quiet "${features[@]}" -- -D warnings
# The build without Embree (no C++ ray-tracing library; the reference traces through obvhs).
cargo check --no-default-features --quiet
# The browser build (web/): its lints, the page built into target/web for tests/browser.rs,
# and the Node.js package that drives Chromium there.
cargo clippy --quiet -p srrt-web --target wasm32-unknown-unknown -- -D warnings
./scripts/web.sh --build-only
if command -v npm >/dev/null; then
    (cd web/test && npm ci --no-audit --no-fund --loglevel=error)
fi
# Tests that need what this machine lacks (Crytek Sponza in ../shared/scenes, /proc, dpkg)
# pass after listing themselves here (tests/common: skip); the count is the summary's last line.
skipped=target/tmp/skipped-tests.txt
mkdir -p target/tmp
rm -f "$skipped"
cargo test --quiet "${features[@]}"
# The second Vulkan implementation: the representation's entries against the CPU's, the
# appends and fills under contention, and the glossy pixels' list and denoiser again, on
# SwiftShader, whose fragment shaders run on many threads at once (lavapipe's one at a time).
# tests/devices.rs renders on it beside lavapipe.
swiftshader=/usr/lib/chromium/vk_swiftshader_icd.json
if [[ -f $swiftshader ]]; then
    echo "the representation, contention and glossy tests on SwiftShader:"
    VK_ICD_FILENAMES=$swiftshader cargo test --quiet "${features[@]}" --test representation --test contention \
        --test glossy
fi
# The image tests once more within exactly WebGPU's default limits (the G-buffer in two passes,
# one chunk of entries: docs/ARCHITECTURE.md, "Limits the renderer needs").
echo "the image tests within WebGPU's default limits:"
SRRT_LIMITS=webgpu cargo test --quiet "${features[@]}" --test gbuffer --test trace --test reference --test glossy
if [[ -s $skipped ]]; then
    # Once each (the reruns above skip what the first run skipped).
    sort -u "$skipped" -o "$skipped"
    echo "$(wc -l <"$skipped") tests skipped (what they need is not on this machine):"
    sed 's/^/  /' "$skipped"
else
    echo "0 tests skipped"
fi
