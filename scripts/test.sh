#!/usr/bin/env bash
# The test command of README.md: setup, formatting, lints, then every test (on lavapipe when
# there is no GPU). Tests that need ../shared/scenes skip, saying so, when it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"
cargo fmt --check
cargo clippy --all-targets --quiet -- -D warnings
cargo test --quiet
