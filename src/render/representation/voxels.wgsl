// The coarse layer (the paper's §3.1.1, §3.2.1): an N³ voxel grid over the scene box, each
// voxel holding the average of the |normals| of the triangles that touch it.
// The paper (after Crassin & Green 2012) keeps a moving average in RGBA8, updated by a
// compare-exchange loop; its result depends on the order in which fragments arrive, and a
// voxel's dominant axis decides where its fragments are stored. Here each fragment adds its
// |normal| in 20.12 fixed point to three sums and 1 to a count with atomic adds, which are
// exact and commute, and `resolve` packs the average into the same RGBA8 state: two builds of
// a frame agree bit for bit, whatever the order.
// One draw, three vertices per triangle, pulled from the scene's vertex buffer: each triangle
// is projected along its dominant axis and rasterized *conservatively* by edge shifting
// (Hasselgren et al. 2005) with the triangle's bounding box as the clip, so that every voxel a
// triangle touches is updated once. Prepended by grid.wgsl and vertex.wgsl.

@group(0) @binding(0) var<storage, read> vertices: array<Vertex>;
@group(0) @binding(1) var<uniform> grid: Grid;
@group(0) @binding(2) var<storage, read_write> voxels: array<atomic<u32>>;
// [0]: voxels whose sums may have wrapped (more than 2^20 fragments; must stay 0);
// [1]: filled voxels (counted by resolve).
@group(0) @binding(3) var<storage, read_write> counters: array<atomic<u32>>;
// Per voxel, two words in each: the sums of |normal| x and y in fixed point; the sum of z and
// the fragment count. (Two buffers, not four: the pass binds 7 storage buffers, within
// WebGPU's 8 per stage; two words a voxel, Sponza's 256³ grid fills one 128 MiB binding.)
@group(0) @binding(4) var<storage, read_write> sums_xy: array<atomic<u32>>;
@group(0) @binding(7) var<storage, read_write> sums_z_count: array<atomic<u32>>;
// One bit a voxel: it holds static fragments. The whole grid's resolve sets it where a voxel
// holds fragments (the static meshes', or all); the moving builds' resolves read it, so that
// the whole grid's sums need not outlive its build (voxels.rs).
@group(0) @binding(8) var<storage, read_write> static_mask: array<atomic<u32>>;
@group(0) @binding(9) var<storage, read> region: VoxelRegion;

// The voxels the sums cover: the whole grid, or (selective refresh) the box the moving meshes
// stay inside. keep_static: the voxels that hold static fragments keep their state.
// mark_static: the whole grid's build marks those voxels (where moving builds follow).
struct VoxelRegion {
    origin: vec3<u32>,
    keep_static: u32,
    size: vec3<u32>,
    mark_static: u32,
}

const OUTSIDE: u32 = 0xffffffffu;

// The sums' index of a grid cell (OUTSIDE: not in the region).
fn region_index(cell: vec3<u32>) -> u32 {
    if any(cell < region.origin) || any(cell - region.origin >= region.size) {
        return OUTSIDE;
    }
    let local = cell - region.origin;
    return (local.z * region.size.y + local.y) * region.size.x + local.x;
}

const FIXED_ONE: f32 = 4096.0;

struct Fragment {
    @builtin(position) clip: vec4<f32>,
    // The triangle's bounds in (u, v): min.xy, max.xy.
    @location(0) @interpolate(flat) bounds_uv: vec4<f32>,
    // Its plane, w = x·u + y·v + z, and its w range (min, max) in .w and below.
    @location(1) @interpolate(flat) plane: vec3<f32>,
    @location(2) @interpolate(flat) w_range: vec2<f32>,
    @location(3) @interpolate(flat) abs_normal: vec3<f32>,
    @location(4) @interpolate(flat) axis: u32,
}

@vertex
fn vs_main(@builtin(vertex_index) vid: u32) -> Fragment {
    let t = vid / 3u;
    let k = vid % 3u;
    let p0 = vertices[3u * t].position;
    let p1 = vertices[3u * t + 1u].position;
    let p2 = vertices[3u * t + 2u].position;
    let n = cross(p1 - p0, p2 - p0);
    let an = abs(n);
    let axis = largest_axis(n);
    let scale = f32(grid.voxels) / grid.box_size;
    let g = array<vec3<f32>, 3>(
        to_uvw((p0 - grid.box_min) * scale, axis),
        to_uvw((p1 - grid.box_min) * scale, axis),
        to_uvw((p2 - grid.box_min) * scale, axis),
    );
    let lo = min(min(g[0], g[1]), g[2]);
    let hi = max(max(g[0], g[1]), g[2]);
    let ng = cross(g[1] - g[0], g[2] - g[0]);
    let q = conservative_corner(g, k);

    var out: Fragment;
    let size = f32(grid.voxels);
    out.clip = vec4<f32>(q.x / size * 2.0 - 1.0, 1.0 - q.y / size * 2.0, 0.5, 1.0);
    out.bounds_uv = vec4<f32>(lo.xy, hi.xy);
    let dw_du = -ng.x / ng.z;
    let dw_dv = -ng.y / ng.z;
    out.plane = vec3<f32>(dw_du, dw_dv, g[0].z - dw_du * g[0].x - dw_dv * g[0].y);
    out.w_range = vec2<f32>(lo.z, hi.z);
    out.abs_normal = an / max(length(an), 1e-30);
    out.axis = axis;
    return out;
}

// One fragment's |normal| into its voxel's sums: exact, in any order.
fn accumulate(index: u32, abs_normal: vec3<f32>) {
    let q = vec3<u32>(round(abs_normal * FIXED_ONE));
    atomicAdd(&sums_xy[2u * index], q.x);
    atomicAdd(&sums_xy[2u * index + 1u], q.y);
    atomicAdd(&sums_z_count[2u * index], q.z);
    atomicAdd(&sums_z_count[2u * index + 1u], 1u);
}

@fragment
fn fs_main(in: Fragment) -> @location(0) vec4<f32> {
    let c = in.clip.xy; // the pixel centre, in voxel units
    let eps = 1e-4;
    if overlaps_bounds(c, in.bounds_uv.xy, in.bounds_uv.zw) {
        // The depths the triangle's plane takes over this pixel, within the triangle's own.
        let w_centre = in.plane.x * c.x + in.plane.y * c.y + in.plane.z;
        let half = 0.5 * (abs(in.plane.x) + abs(in.plane.y));
        let w_lo = max(w_centre - half, in.w_range.x) - eps;
        let w_hi = min(w_centre + half, in.w_range.y) + eps;
        let last = f32(grid.voxels - 1u);
        let u = u32(clamp(floor(c.x), 0.0, last));
        let v = u32(clamp(floor(c.y), 0.0, last));
        let w_first = u32(clamp(floor(w_lo), 0.0, last));
        let w_last = u32(clamp(floor(w_hi), 0.0, last));
        // Projected along its dominant axis a triangle's depth changes by at most 2 voxels
        // across one pixel, so this touches at most 3 voxels (bound 4).
        for (var w = w_first; w <= w_last && w < w_first + 4u; w++) {
            let index = region_index(from_uvw(vec3<u32>(u, v, w), in.axis));
            if index != OUTSIDE {
                accumulate(index, in.abs_normal);
            }
        }
    }
    return vec4<f32>(0.0);
}

// The sums into each voxel's packed state: the average |normal| in bytes 0–2 and the count,
// saturating at 127, in byte 3 (grid.wgsl). Also counts the filled voxels for the statistics
// (one atomic per workgroup), so that no other pass walks the grid. Over the region: with
// keep_static (selective refresh), a voxel that holds static fragments keeps the state the
// static build gave it, so static entries never change axis ("the static axis wins"); every
// other voxel of the region takes the moving meshes' state, or none (where they have left).
// Either way MOVING_FRAGMENTS marks the voxels that hold moving fragments now (the trace walks
// the moving lists through those only).
var<workgroup> filled_in_group: atomic<u32>;

@compute @workgroup_size(256)
fn resolve(@builtin(global_invocation_id) id: vec3<u32>, @builtin(local_invocation_index) local: u32,
           @builtin(num_workgroups) groups: vec3<u32>) {
    let index = id.x + id.y * groups.x * 256u;
    let size = region.size;
    if index < size.x * size.y * size.z {
        let cell = region.origin + vec3<u32>(index % size.x, (index / size.x) % size.y, index / (size.x * size.y));
        let voxel = voxel_index(cell, grid.voxels);
        let count = atomicLoad(&sums_z_count[2u * index + 1u]);
        let moving = select(0u, MOVING_FRAGMENTS, region.keep_static != 0u && count > 0u);
        let bit = 1u << (voxel % 32u);
        if region.keep_static != 0u && (atomicLoad(&static_mask[voxel / 32u]) & bit) != 0u {
            atomicStore(&voxels[voxel], (atomicLoad(&voxels[voxel]) & ~MOVING_FRAGMENTS) | moving);
        } else {
            var state = 0u;
            if count > 0u {
                if count > (1u << 20u) {
                    atomicAdd(&counters[0], 1u);
                }
                let sum = vec3<f32>(
                    f32(atomicLoad(&sums_xy[2u * index])),
                    f32(atomicLoad(&sums_xy[2u * index + 1u])),
                    f32(atomicLoad(&sums_z_count[2u * index])),
                );
                let average = sum / (f32(count) * FIXED_ONE);
                state = (pack4x8unorm(vec4<f32>(average, 0.0)) & 0x00ffffffu) | (min(count, 127u) << 24u);
                atomicAdd(&filled_in_group, 1u);
                if region.mark_static != 0u {
                    atomicOr(&static_mask[voxel / 32u], bit);
                }
            }
            atomicStore(&voxels[voxel], state | moving);
        }
    }
    workgroupBarrier();
    if local == 0u {
        let n = atomicLoad(&filled_in_group);
        if n > 0u {
            atomicAdd(&counters[1], n);
        }
    }
}

// After every resolve: the word (grid.wgsl) of each brick the region touches, from its
// voxels' states. One invocation per brick, BRICK³ loads.
@compute @workgroup_size(64)
fn bricks(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let index = id.x + id.y * groups.x * 64u;
    let n = grid.voxels;
    let nb = bricks_per_axis(n);
    // The region's bricks (VoxelRegion::bricks in voxels.rs).
    let lo = region.origin / BRICK;
    let count = (region.origin + region.size - 1u) / BRICK - lo + 1u;
    if index >= count.x * count.y * count.z {
        return;
    }
    let brick = lo + vec3<u32>(index % count.x, (index / count.x) % count.y, index / (count.x * count.y));
    let first = brick * BRICK;
    var word = 0u;
    for (var k = 0u; k < BRICK * BRICK * BRICK; k++) {
        let cell = first + vec3<u32>(k % BRICK, (k / BRICK) % BRICK, k / (BRICK * BRICK));
        if all(cell < vec3<u32>(n)) {
            let state = atomicLoad(&voxels[voxel_index(cell, n)]);
            word |= select(0u, BRICK_FILLED, (state >> 24u) > 0u) | select(0u, BRICK_MOVING, (state & MOVING_FRAGMENTS) != 0u);
        }
    }
    atomicStore(&voxels[n * n * n + voxel_index(brick, nb)], word);
}
