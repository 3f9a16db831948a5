#!/usr/bin/env bash
# The paper's frame measured on whatever Vulkan device this machine has (issue 19), with no
# network: `srrt info`, then each scene in every scenario and layout, the paper's settings,
# statistics JSON and images into OUTDIR, each image checked against an expected one, and one
# table, OUTDIR/summary.md.
#
#   scripts/gpu-bench.sh [--quick] [--expected DIR] [--bin SRRT] [--scenes a,b] [--screen-space on|off] OUTDIR
#   scripts/gpu-bench.sh [--quick] --make-expected DIR       (the reference images, with Embree)
#
# Runs, per scene: none; full and selective in each layout (packed, paged); bvh — each with
# `--refresh all` (the paper's frame: construction every frame) — and selective packed with
# `--refresh moving` (the default: a static scene's representation kept). Each run NAME
# (sphere_selective_packed, …) writes NAME.png, NAME.stats.json and NAME.log; with --expected,
# NAME.compare.json (`srrt compare` against DIR/NAME.png, else DIR/SCENE_none.png for `none`
# and DIR/SCENE.png for the rest, which --make-expected writes with `srrt reference`). An image
# over the bound (--bound, % perceptible pixels; the tests' 0.55) or a failed run makes the
# script exit 1, after summary.md says which; nothing already written is lost.
#
# Settings: 1920×1080, A-buffers 1024², the scenes' voxel grids, --warmup 3 --repeat 20, scenes
# sphere, teapot, sponza (SRRT_SCENES says where Crytek Sponza is). --quick: 480×270, A-buffers
# 256², --warmup 1 --repeat 2, sphere and teapot (the test suite runs it on lavapipe).
# The binary: --bin, else $SRRT_BIN, else target/release/srrt, else built here (offline).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"

usage() { sed -n '7,8p' "$0" | sed 's/^# *//'; }
die() { echo "gpu-bench.sh: $*" >&2; exit 2; }

quick=0 expected="" make_expected="" bin="${SRRT_BIN:-}" scenes="" bound=0.55 out="" screen_space=off
while [ $# -gt 0 ]; do
    case "$1" in
        --quick) quick=1 ;;
        --expected) [ $# -ge 2 ] || die "--expected needs a folder"; expected="$2"; shift ;;
        --make-expected) [ $# -ge 2 ] || die "--make-expected needs a folder"; make_expected="$2"; shift ;;
        --bin) [ $# -ge 2 ] || die "--bin needs a path"; bin="$2"; shift ;;
        --scenes) [ $# -ge 2 ] || die "--scenes needs a list"; scenes="$2"; shift ;;
        --bound) [ $# -ge 2 ] || die "--bound needs a number"; bound="$2"; shift ;;
        --screen-space) [ $# -ge 2 ] || die "--screen-space needs on or off"; screen_space="$2"; shift ;;
        -h|--help) usage; exit 0 ;;
        -*) usage >&2; die "unknown option $1" ;;
        *) [ -z "$out" ] || die "one OUTDIR only (got $out and $1)"; out="$1" ;;
    esac
    shift
done
[ -n "$out" ] || [ -n "$make_expected" ] || { usage >&2; die "OUTDIR is missing"; }
case "$screen_space" in on|off) ;; *) die "--screen-space takes on or off, not '$screen_space'" ;; esac
[ -z "$expected" ] || [ -d "$expected" ] || die "--expected $expected is not a folder"

if [ "$quick" = 1 ]; then
    width=480 height=270 abuffer=256 warmup=1 repeat=2 scenes="${scenes:-sphere,teapot}"
else
    width=1920 height=1080 abuffer=1024 warmup=3 repeat=20 scenes="${scenes:-sphere,teapot,sponza}"
fi
IFS=, read -r -a scene_list <<<"$scenes"

if [ -z "$bin" ]; then
    bin="$root/target/release/srrt"
    if [ ! -x "$bin" ]; then
        command -v cargo >/dev/null || die "no srrt binary (give --bin or SRRT_BIN) and no cargo to build one"
        (cd "$root" && cargo build --release --offline --quiet) || die "cannot build srrt (cargo build --release --offline)"
    fi
fi
[ -x "$bin" ] || die "$bin is not an executable"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"
size=(--width "$width" --height "$height")

if [ -n "$make_expected" ]; then
    mkdir -p "$make_expected"
    for scene in "${scene_list[@]}"; do
        "$bin" reference --scene "$scene" "${size[@]}" --out "$make_expected/$scene.png"
        "$bin" reference --scene "$scene" "${size[@]}" --bounces 0 --out "$make_expected/${scene}_none.png"
    done
    exit 0
fi

mkdir -p "$out"
{
    "$bin" info
    echo "settings: ${width}×${height}, A-buffers ${abuffer}², --warmup $warmup --repeat $repeat"
    echo "binary:   $bin ($("$bin" --version))"
    echo "date:     $(date -u '+%Y-%m-%d %H:%M UTC'), $(uname -srm)"
    echo "command:  scripts/gpu-bench.sh$([ "$quick" = 1 ] && echo ' --quick')${expected:+ --expected $expected} $out"
} | tee "$out/info.txt"

stats=()
# run NAME SCENE ARGS…: one render, its image checked against the expected one if there is one.
run() {
    local name="$1" scene="$2"
    shift 2
    stats+=("$out/$name.stats.json")
    rm -f "$out/$name.stats.json" "$out/$name.compare.json"
    echo "== $name"
    if ! "$bin" render --scene "$scene" "${size[@]}" --abuffer "$abuffer" --warmup "$warmup" --repeat "$repeat" \
        --screen-space "$screen_space" "$@" --out "$out/$name.png" --stats "$out/$name.stats.json" >"$out/$name.log" 2>&1; then
        tail -n 3 "$out/$name.log"
        rm -f "$out/$name.stats.json"
        return 0
    fi
    grep '^ms ' "$out/$name.log" || true
    [ -n "$expected" ] || return 0
    local scenario="${name#"${scene}_"}" want="$expected/$name.png"
    scenario="${scenario%%_*}"
    if [ ! -f "$want" ]; then
        if [ "$scenario" = none ]; then want="$expected/${scene}_none.png"; else want="$expected/$scene.png"; fi
    fi
    if [ -f "$want" ]; then
        "$bin" compare --json "$want" "$out/$name.png" >"$out/$name.compare.json" 2>>"$out/$name.log" ||
            { echo "compare failed" >>"$out/$name.log"; rm -f "$out/$name.compare.json" "$out/$name.stats.json"; }
    else
        echo "   (no expected image $want)"
    fi
}

for scene in "${scene_list[@]}"; do
    run "${scene}_none" "$scene" --scenario none --refresh all
    for scenario in full selective; do
        for layout in packed paged; do
            run "${scene}_${scenario}_${layout}" "$scene" --scenario "$scenario" --layout "$layout" --refresh all
        done
    done
    run "${scene}_bvh" "$scene" --scenario bvh --refresh all
    run "${scene}_selective_packed_kept" "$scene" --scenario selective --layout packed --refresh moving
done

"$bin" summary --bound "$bound" --info "$out/info.txt" --out "$out/summary.md" "${stats[@]}" || status=$?
cat "$out/summary.md"
exit "${status:-0}"
