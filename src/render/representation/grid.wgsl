// The scene box shared by the voxel grid (N³) and the three A-buffer projections (M² each),
// and the axis conventions of both. For a projection down `axis`, a point has coordinates
// (u, v, w): u, v across the projection and w, the depth, along the axis:
//   axis 0 (x): (y, z, x)    axis 1 (y): (z, x, y)    axis 2 (z): (x, y, z)
// A voxel's packed state has the layout of Crassin & Green's RGBA8 moving average: the average
// of |normal| in bytes 0–2 and a count saturating at 127 in bits 24–30 (voxels.wgsl resolves
// it from exact sums); bit 31 (selective refresh) marks a voxel that holds moving fragments.

struct Grid {
    box_min: vec3<f32>,
    box_size: f32,
    // N and M.
    voxels: u32,
    abuffer: u32,
    // 0: dominant-axis mode (the paper), 1: all-axes mode (Hu et al. 2014). A-buffer pass only.
    all_axes: u32,
    _pad: u32,
}

fn to_uvw(p: vec3<f32>, axis: u32) -> vec3<f32> {
    switch axis {
        case 0u: { return p.yzx; }
        case 1u: { return p.zxy; }
        default: { return p; }
    }
}

fn from_uvw(q: vec3<u32>, axis: u32) -> vec3<u32> {
    switch axis {
        case 0u: { return q.zxy; }
        case 1u: { return q.yzx; }
        default: { return q; }
    }
}

fn from_uvw_f32(q: vec3<f32>, axis: u32) -> vec3<f32> {
    switch axis {
        case 0u: { return q.zxy; }
        case 1u: { return q.yzx; }
        default: { return q; }
    }
}

const MOVING_FRAGMENTS: u32 = 0x80000000u;

fn voxel_index(cell: vec3<u32>, n: u32) -> u32 {
    return (cell.z * n + cell.y) * n + cell.x;
}

// The occupancy level: bricks of BRICK³ voxels, one word each after the N³ voxel states — bit
// 0: some voxel of the brick is filled, bit 1: some voxel holds moving fragments — so that a
// ray crosses an empty brick without reading its voxels.
const BRICK: u32 = 4u;
const BRICK_FILLED: u32 = 1u;
const BRICK_MOVING: u32 = 2u;

fn bricks_per_axis(n: u32) -> u32 {
    return (n + BRICK - 1u) / BRICK;
}

// The word of the brick holding `cell`.
fn brick_word_index(cell: vec3<u32>, n: u32) -> u32 {
    return n * n * n + voxel_index(cell / BRICK, bricks_per_axis(n));
}

// The axis of the largest |component| of `n`; ties go to the lower axis.
fn largest_axis(n: vec3<f32>) -> u32 {
    let a = abs(n);
    if a.x >= a.y && a.x >= a.z {
        return 0u;
    }
    return select(2u, 1u, a.y >= a.z);
}

// A voxel's dominant axis: that of its largest averaged |normal| component.
fn dominant_axis(state: u32) -> u32 {
    return largest_axis(unpack4x8unorm(state).xyz);
}

// Conservative rasterization by edge shifting (Hasselgren et al. 2005), shared by the voxel and
// A-buffer passes. `g` is a triangle in pixel units of a projection (.xy across it); returns its
// corner `k` moved out so that every pixel whose square the triangle overlaps has its centre
// inside the enlarged triangle. With `overlaps_bounds` in the fragment stage this is the exact
// overlap test of the triangle and the pixel square (their separating axes: the three edge
// normals and the two pixel axes).
fn conservative_corner(g: array<vec3<f32>, 3>, k: u32) -> vec2<f32> {
    var h = g;
    // Orient the edges so the interior is on their positive side.
    let ng = cross(h[1] - h[0], h[2] - h[0]);
    let orient = select(-1.0, 1.0, ng.z > 0.0);
    // Relative to the corner: the lines' constant terms are products of coordinates, which at
    // hundreds of pixels from the origin would lose a tiny triangle's edges to rounding.
    let origin = h[k].xy;
    let prev = h[(k + 2u) % 3u].xy - origin;
    let cur = vec2<f32>(0.0);
    let next = h[(k + 1u) % 3u].xy - origin;
    // Shift both edges at this corner outwards by the half-pixel extent along their normal
    // (the pixel square's support), then meet them: the corner of the enlarged triangle.
    var e_in = edge_line(prev, cur) * orient;
    var e_out = edge_line(cur, next) * orient;
    e_in.z += 0.5 * (abs(e_in.x) + abs(e_in.y)) * 1.001;
    e_out.z += 0.5 * (abs(e_out.x) + abs(e_out.y)) * 1.001;
    let m = cross(e_in, e_out);
    let lo = min(min(h[0], h[1]), h[2]);
    let hi = max(max(h[0], h[1]), h[2]);
    // Nearly parallel edges put the corner far away; the fragment stage clips to the bounds.
    // Clamping the corner turns its edges in, so it reaches far: at 4 pixels out, slivers lost
    // the pixels they lie in (13% of a thin column's 1 mm facets had no A-buffer fragment).
    if abs(m.z) > 1e-20 {
        return clamp(origin + m.xy / m.z, lo.xy - 64.0, hi.xy + 64.0);
    }
    return origin;
}

// The line through a and b as (a, b, c) with a·u + b·v + c = 0, positive to the left.
fn edge_line(a: vec2<f32>, b: vec2<f32>) -> vec3<f32> {
    return cross(vec3<f32>(a, 1.0), vec3<f32>(b, 1.0));
}

// Whether the pixel centred at `c` overlaps the bounds [lo, hi] (a hair generous).
fn overlaps_bounds(c: vec2<f32>, lo: vec2<f32>, hi: vec2<f32>) -> bool {
    let eps = 1e-4;
    return all(c + 0.5 + eps >= lo) && all(c - 0.5 - eps <= hi);
}
