#!/usr/bin/env bash
# The test command of README.md: setup, formatting, lints, the build without Embree, then every
# test (on lavapipe when there is no GPU). Tests that need ../shared/scenes skip, saying so, when
# it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"
cargo fmt --check
cargo clippy --all-targets --quiet -- -D warnings
# The build without Embree (no C++ ray-tracing library; the reference traces through obvhs).
cargo check --no-default-features --quiet
cargo test --quiet
