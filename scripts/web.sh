#!/usr/bin/env bash
# Builds srrt for the browser (web/: the renderer compiled to WebAssembly on WebGPU) and serves
# the page on localhost, printing its address. Open it in a browser with WebGPU (Chrome,
# Edge; Firefox Nightly, Safari Technology Preview).
#
#   scripts/web.sh [--port P] [--build-only]
#
# --port P      serve on port P (default 8080)
# --build-only  build into target/web and stop (the test suite does this)
#
# The page's URL parameters choose what renders first: scene (sphere, teapot, sphere-animated,
# teapot-animated; sponza where $SRRT_SCENES/crytek-sponza or ../shared/scenes/crytek-sponza
# is: it is served beside the page), scenario (none, full, selective, bvh), width, height,
# layout (packed, paged), camera (orbit, fly, path), snap (1: vertices snapped as `srrt render
# --snap-vertices`), frames (render at least N frames). Needs the wasm32-unknown-unknown target
# (rustup), wasm-bindgen-cli at the version in Cargo.lock (installed into target/tools when
# missing) and python3 to serve.
set -euo pipefail
cd "$(dirname "$0")/.."

port=8080
serve=1
while [[ $# -gt 0 ]]; do
    case $1 in
    --port)
        [[ $# -ge 2 && $2 =~ ^[0-9]+$ ]] || { echo "web.sh: --port needs a number" >&2; exit 2; }
        port=$2
        shift 2
        ;;
    --build-only) serve=0; shift ;;
    -h | --help) sed -n '2,/^set -e/p' "$0" | grep '^#' | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "web.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    esac
done
say() { echo "web.sh: $*" >&2; }

if ! rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown; then
    say "adding the Rust target wasm32-unknown-unknown"
    rustup target add wasm32-unknown-unknown
fi
# The command-line tool must be the very version of the wasm-bindgen crate the build links.
version=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/[^0-9.]/, ""); print }' Cargo.lock)
bindgen=target/tools/bin/wasm-bindgen
if [[ ! -x $bindgen ]] || [[ $($bindgen --version) != "wasm-bindgen $version" ]]; then
    say "installing wasm-bindgen-cli $version into target/tools (once; a few minutes)"
    cargo install --quiet wasm-bindgen-cli --version "$version" --root target/tools
fi

say "building web/ for wasm32-unknown-unknown (release)"
cargo build --quiet -p srrt-web --target wasm32-unknown-unknown --release
out=target/web
rm -rf "$out.new"
mkdir -p "$out.new"
$bindgen --target web --no-typescript --out-dir "$out.new/pkg" target/wasm32-unknown-unknown/release/srrt_web.wasm
cp web/index.html web/main.js "$out.new/"
# Crytek Sponza beside the page, where it is here; scenes.json tells the page what it may offer.
extra='[]'
for sponza in "${SRRT_SCENES:-}/crytek-sponza" ../shared/scenes/crytek-sponza; do
    if [[ -f $sponza/sponza.obj ]]; then
        mkdir -p "$out.new/scenes"
        ln -s "$(cd "$sponza" && pwd)" "$out.new/scenes/crytek-sponza"
        say "serving Crytek Sponza from $sponza"
        extra='["sponza"]'
        break
    fi
done
echo "$extra" >"$out.new/scenes.json"
rm -rf "$out"
mv "$out.new" "$out"
wasm=$out/pkg/srrt_web_bg.wasm
say "built $out: $wasm is $(($(stat -c %s "$wasm") / 1024)) KiB, $(($(gzip -9 -c "$wasm" | wc -c) / 1024)) KiB gzipped"

if [[ $serve = 1 ]]; then
    echo "srrt in the browser: http://localhost:$port/?scene=sphere&scenario=selective"
    exec python3 -m http.server "$port" --bind 127.0.0.1 --directory "$out"
fi
