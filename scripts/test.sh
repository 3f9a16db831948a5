#!/usr/bin/env bash
# The test command of README.md: setup, formatting, lints, the build without Embree, then every
# test (on lavapipe when there is no GPU). Tests that need ../shared/scenes skip, saying so, when
# it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"
cargo fmt --check
# The features of this system's Embree (empty: Embree 3, the default).
read -r -a features <<<"$(./scripts/embree-features.sh)"
cargo clippy --all-targets --quiet "${features[@]}" -- -D warnings
# The build without Embree (no C++ ray-tracing library; the reference traces through obvhs).
cargo check --no-default-features --quiet
# Tests that need what this machine lacks (Crytek Sponza in ../shared/scenes, /proc, dpkg)
# pass after listing themselves here (tests/common: skip); the count is the summary's last line.
skipped=target/tmp/skipped-tests.txt
mkdir -p target/tmp
rm -f "$skipped"
cargo test --quiet "${features[@]}"
if [[ -s $skipped ]]; then
    echo "$(wc -l <"$skipped") tests skipped (what they need is not on this machine):"
    sort "$skipped" | sed 's/^/  /'
else
    echo "0 tests skipped"
fi
