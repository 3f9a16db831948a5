#!/usr/bin/env bash
# srrt against Blender Cycles on the same glTF files (issue 33): the scenes of
# scripts/gltf_test_scenes.py (a metal/roughness grid of balls over a polished metal floor, a
# red Box-like cube on it), rendered by Cycles with its light paths limited to what srrt
# computes (scripts/blender_render.py: direct light without shadows, an unoccluded ambient,
# one specular bounce, no diffuse interreflection; the lights calibrated to srrt's units) and by
# srrt (16 glossy rays over 16 frames: converged; and the default first frame), compared by FLIP.
#
# Usage: scripts/blender-compare.sh [--width W] [--height H] [--samples S] [OUT_DIR]
# (default 960×540, 1024 Cycles samples, OUT_DIR target/blender-compare). Installs Debian's
# blender and python3-numpy when missing.
set -euo pipefail
cd "$(dirname "$0")/.."
width=960 height=540 samples=1024 out=target/blender-compare
while (($#)); do
    case $1 in
        --width) width=$2; shift 2 ;;
        --height) height=$2; shift 2 ;;
        --samples) samples=$2; shift 2 ;;
        -h | --help) sed -n '2,12p' "$0"; exit 0 ;;
        *) out=$1; shift ;;
    esac
done
# (Debian's blender runs on the system's Python: its numpy, not another python3's on PATH.)
if ! command -v blender >/dev/null || ! /usr/bin/python3 -c 'import numpy' 2>/dev/null; then
    sudo=""; [[ $(id -u) == 0 ]] || sudo=sudo
    echo "blender-compare: installing Debian's blender and python3-numpy"
    $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -q blender python3-numpy >/dev/null
fi
cargo build --release --quiet --bin srrt
srrt=target/release/srrt
mkdir -p "$out"
python3 scripts/gltf_test_scenes.py "$out/scenes"
# srrt's world for a glTF file (src/scene/builder.rs): its background, and its ambient light.
background=0.05,0.06,0.09 ambient=0.08,0.08,0.08
for scene in grid box; do
    gltf=$out/scenes/$scene.gltf
    echo "blender-compare: $scene: Cycles, $samples samples"
    blender -b --python scripts/blender_render.py -- "$gltf" "$out/$scene-cycles.png" \
        "$width" "$height" "$samples" "$ambient" "$background" >"$out/$scene-cycles.log" 2>&1
    for run in converged first; do
        if [[ $run == converged ]]; then args=(--glossy-rays 16 --warmup 15); else args=(--warmup 0); fi
        "$srrt" render --scene "$gltf" --scenario bvh --width "$width" --height "$height" "${args[@]}" \
            --out "$out/$scene-srrt-$run.png" >/dev/null 2>&1
        "$srrt" compare "$out/$scene-cycles.png" "$out/$scene-srrt-$run.png" \
            --diff "$out/$scene-flip-$run.png" --json >"$out/$scene-$run.json"
        python3 -c "import json,sys; c=json.load(open(sys.argv[1])); print(f'{sys.argv[2]}, srrt {sys.argv[3]}: FLIP {c[\"flip_mean\"]:.4f}, {c[\"perceptible_percent\"]:.2f}% perceptible')" \
            "$out/$scene-$run.json" "$scene" "$run"
    done
done
