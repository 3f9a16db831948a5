//! The two-level representation against exact CPU expectations: conservative voxels (SAT),
//! A-buffer lists (conservative rasterization), the two storage modes, contention and overflow.

mod common;
use glam::{DVec2, DVec3, UVec3, Vec3};
use srrt::Scenario;
use srrt::render::representation::grid::{dominant_axis, from_uvw, largest_axis, to_uvw, voxel_count, voxel_index};
use srrt::render::representation::pool::PoolReadback;
use srrt::scene::Scene;
use std::collections::BTreeMap;
use std::path::Path;

/// (axis, texel index) of an A-buffer list.
type Texel = (usize, usize);
/// A stored fragment with where it is: (axis, texel, entry).
type Placed = (usize, usize, srrt::render::representation::entries::Entry);
/// What the CPU rasterizer expects at a texel: (triangle id, depth, normal).
type Expected = BTreeMap<Texel, Vec<(u32, f64, DVec3)>>;

/// Every voxel a triangle overlaps (SAT, against the voxel shrunk by 10⁻³) must be filled.
fn check_conservative_voxels(name: &str) {
    let gpu = common::gpu();
    let scene = srrt::scene::load(name).unwrap();
    let n = 64;
    let (stats, states, _) = common::build_representation(&gpu, &scene, Scenario::Selective, n, 64);
    let cube = scene.bounds().enclosing_cube();
    let cell = cube.size as f64 / n as f64;
    let min = cube.min.as_dvec3();
    let mut overlapped = vec![false; (n * n * n) as usize];
    for t in scene.triangles() {
        let tri = t.mesh.triangles[t.local].map(|i| t.mesh.positions[i as usize].as_dvec3());
        let lo = tri.iter().fold(DVec3::INFINITY, |a, &p| a.min(p));
        let hi = tri.iter().fold(DVec3::NEG_INFINITY, |a, &p| a.max(p));
        let first = ((lo - min) / cell).floor().max(DVec3::ZERO).as_uvec3();
        let last = ((hi - min) / cell).floor().min(DVec3::splat(n as f64 - 1.0)).as_uvec3();
        for z in first.z..=last.z {
            for y in first.y..=last.y {
                for x in first.x..=last.x {
                    let centre = min + (DVec3::new(x as f64, y as f64, z as f64) + 0.5) * cell;
                    if common::triangle_overlaps_box(tri, centre, DVec3::splat(cell * 0.5 * (1.0 - 1e-3))) {
                        overlapped[voxel_index(UVec3::new(x, y, z), n)] = true;
                    }
                }
            }
        }
    }
    let (mut holes, mut extra, mut filled) = (0, 0, 0);
    for (i, &s) in states.iter().enumerate() {
        let is_filled = voxel_count(s) > 0;
        filled += is_filled as u64;
        holes += (overlapped[i] && !is_filled) as u64;
        extra += (!overlapped[i] && is_filled) as u64;
    }
    let needed = overlapped.iter().filter(|&&o| o).count() as u64;
    eprintln!("{name}: {needed} voxels overlapped, {filled} filled, {holes} holes, {extra} extra");
    assert_eq!(holes, 0, "{name}: conservative voxelization left holes");
    assert_eq!(stats.voxels.filled, filled, "{name}: census");
    assert_eq!(stats.voxels.saturated, 0);
    // Edge shifting over-covers near sharp corners and along the depth of steep triangles.
    assert!(extra * 4 < needed, "{name}: {extra} extra voxels for {needed} needed");
}

#[test]
fn voxels_are_conservative_sphere() {
    check_conservative_voxels("sphere");
}

#[test]
fn voxels_are_conservative_teapot() {
    check_conservative_voxels("teapot");
}

/// The stored fragments of a pool: (axis, texel) → sorted triangle ids, plus every entry.
fn walk(pool: &PoolReadback) -> (BTreeMap<Texel, Vec<u32>>, Vec<Placed>, [u64; 3]) {
    let texels = pool.texels_per_axis as usize;
    let (mut lists, mut all, mut pages) = (BTreeMap::new(), Vec::new(), [0u64; 3]);
    for t in 0..3 * texels {
        let (entries, walked) = pool.list(t);
        let axis = t / texels;
        pages[axis] += walked.len() as u64;
        if entries.is_empty() {
            continue;
        }
        let mut ids: Vec<u32> = entries.iter().map(|e| e.triangle_id).collect();
        ids.sort();
        lists.insert((axis, t % texels), ids);
        all.extend(entries.into_iter().map(|e| (axis, t % texels, e)));
    }
    (lists, all, pages)
}

/// The one rasterization, in f64: every triangle projected along its own dominant axis at M²
/// and rasterized conservatively (every texel whose square it overlaps: the separating axis
/// test); each fragment is the triangle's point nearest the texel centre, kept 1/64 texel
/// inside the texel, at the plane's depth there; it lands in all three projections at (floor
/// of its other two coordinates, its depth). Returns (axis, texel) → (triangle id, depth,
/// normal) of the fragments there. Every overlap must be clear (by 0.01 texel) and every
/// coordinate clear of a texel boundary, else the test geometry has to move.
fn cpu_abuffers(scene: &Scene, m: u32) -> Expected {
    let cube = scene.bounds().enclosing_cube();
    let scale = m as f64 / cube.size as f64;
    let mut out = Expected::new();
    for t in scene.triangles() {
        let idx = t.mesh.triangles[t.local];
        let world = idx.map(|i| t.mesh.positions[i as usize]);
        let normals = idx.map(|i| t.mesh.normals[i as usize].as_dvec3());
        let axis = largest_axis((world[1] - world[0]).cross(world[2] - world[0]));
        let g = world.map(|p| to_uvw(p - cube.min, axis).as_dvec3() * scale);
        let flat = g.map(|p| p.truncate());
        let area = (flat[1] - flat[0]).perp_dot(flat[2] - flat[0]);
        let barycentric = |p: DVec2| {
            let w = |k: usize| (flat[(k + 2) % 3] - flat[(k + 1) % 3]).perp_dot(p - flat[(k + 1) % 3]) / area;
            DVec3::new(w(0), w(1), w(2))
        };
        let lo = g.iter().fold(DVec3::INFINITY, |a, &p| a.min(p));
        let hi = g.iter().fold(DVec3::NEG_INFINITY, |a, &p| a.max(p));
        let span = |l: f64, h: f64| (l - 0.5).floor().max(0.0) as u32..=((h + 0.5).floor() as u32).min(m - 1);
        for v in span(lo.y, hi.y) {
            for u in span(lo.x, hi.x) {
                let corner = DVec2::new(u as f64, v as f64);
                let c = corner + 0.5;
                // How far the square is inside each separating axis's half-plane.
                let mut gaps = vec![c.x + 0.5 - lo.x, hi.x - c.x + 0.5, c.y + 0.5 - lo.y, hi.y - c.y + 0.5];
                for k in 0..3 {
                    let (a, b) = (flat[k], flat[(k + 1) % 3]);
                    let inward = (b - a).perp() * area.signum();
                    gaps.push((inward.dot(c - a) + 0.5 * (inward.x.abs() + inward.y.abs())) / inward.length());
                }
                assert!(
                    gaps.iter().all(|g| g.abs() > 0.01),
                    "texel ({u},{v}) of axis {axis} barely touches a triangle: move the test geometry"
                );
                if gaps.iter().any(|&g| g < 0.0) {
                    continue;
                }
                let on = nearest_on_triangle(flat, barycentric(c));
                let nearest = flat[0] * on.x + flat[1] * on.y + flat[2] * on.z;
                let s = nearest.clamp(corner + 1.0 / 64.0, corner + (1.0 - 1.0 / 64.0));
                let depth = barycentric(s).dot(DVec3::new(g[0].z, g[1].z, g[2].z)).clamp(lo.z, hi.z);
                for x in [s.x, s.y, depth] {
                    let fraction = x - x.floor();
                    assert!(
                        fraction > 1e-3 && fraction < 1.0 - 1e-3,
                        "a fragment of axis {axis} is on a texel boundary ({x}): move the test geometry"
                    );
                }
                let n = (normals[0] * on.x + normals[1] * on.y + normals[2] * on.z).normalize();
                let point = from_uvw(DVec3::new(s.x, s.y, depth), axis);
                for a in 0..3 {
                    let q = to_uvw(point, a);
                    let texel = (q.y.floor() as u32 * m + q.x.floor() as u32) as usize;
                    out.entry((a, texel)).or_default().push((t.id, q.z, n));
                }
            }
        }
    }
    out
}

/// The barycentric coordinates of the point of triangle `g` nearest the point whose
/// coordinates are `w`: that point inside, else the nearest point of the nearest edge.
fn nearest_on_triangle(g: [DVec2; 3], w: DVec3) -> DVec3 {
    if w.min_element() >= 0.0 {
        return w;
    }
    let p = g[0] * w.x + g[1] * w.y + g[2] * w.z;
    (0..3)
        .map(|k| {
            let (a, e) = (g[k], g[(k + 1) % 3] - g[k]);
            let s = ((p - a).dot(e) / e.length_squared()).clamp(0.0, 1.0);
            let mut on = DVec3::ZERO;
            on[k] = 1.0 - s;
            on[(k + 1) % 3] = s;
            (p.distance(a + e * s), on)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap()
        .1
}

/// A cube and axis-aligned quads, every face square: a face's diagonal is then at 45° in its
/// projection, and placed (as the sides are) so that no texel corner or coordinate is near it.
const BOXES: &str = r#"
[[object]]
name = "box"
shape = "cube"
material = "shiny"
scale = [1.1, 1.1, 1.1]
translate = [0.1186, 0.0732, -0.0937]
[[object]]
name = "floor"
shape = "quad"
material = "matte"
scale = [2.8, 1.0, 2.8]
translate = [0.0717, -0.8158, 0.0296]
[[object]]
name = "wall"
shape = "quad"
material = "matte"
scale = [1.8, 1.0, 1.8]
rotate = [0.0, 0.0, -90.0]
translate = [-1.33, 0.1029, 0.194]
[[object]]
name = "screen"
shape = "quad"
material = "shiny"
scale = [0.65, 1.0, 0.65]
rotate = [90.0, 0.0, 0.0]
translate = [0.1963, 0.1854, 1.2754]
[material.shiny]
diffuse = [0.75, 0.5, 0.25]
reflectivity = 0.25
[material.matte]
diffuse = [0.5, 0.5, 0.5]
[[view]]
name = "v"
eye = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]
"#;

/// All-axes mode on a cube and axis-aligned quads: the lists hold exactly the fragments of the
/// CPU's rasterization, each once in each projection, with the right contents.
#[test]
fn abuffer_lists_equal_cpu_rasterization() {
    let gpu = common::gpu();
    let scene = common::scene_from_toml(BOXES, Path::new("."));
    let m = 128;
    let (stats, _, pool) = common::build_representation(&gpu, &scene, Scenario::Full, 16, m);
    let expected = cpu_abuffers(&scene, m);
    let (lists, entries, walked_pages) = walk(&pool);
    let expected_ids: BTreeMap<(usize, usize), Vec<u32>> = expected
        .iter()
        .map(|(k, v)| {
            let mut ids: Vec<u32> = v.iter().map(|e| e.0 / 2).collect();
            ids.sort();
            (*k, ids)
        })
        .collect();
    let faces: BTreeMap<(usize, usize), Vec<u32>> = lists
        .iter()
        .map(|(k, ids)| {
            let mut f: Vec<u32> = ids.iter().map(|id| id / 2).collect();
            f.sort();
            (*k, f)
        })
        .collect();
    assert_eq!(
        faces, expected_ids,
        "every fragment exactly once, in the right texel and axis (by face)"
    );
    let per_axis = |a: usize| {
        expected
            .iter()
            .filter(|((axis, _), _)| *axis == a)
            .map(|(_, v)| v.len() as u64)
            .sum::<u64>()
    };
    let axes = [&stats.abuffer.x, &stats.abuffer.y, &stats.abuffer.z];
    for (a, s) in axes.iter().enumerate() {
        assert_eq!(s.entries, per_axis(a), "axis {a} entry count");
        assert!(s.entries > 1000, "axis {a} sees the geometry");
        assert!(s.allocated_bytes >= s.used_bytes);
        // Waste is the empty slots of the walked pages plus pages taken but never linked.
        let taken = s.allocated_bytes / 128;
        assert!(taken >= walked_pages[a]);
        assert_eq!(
            s.waste_bytes,
            (walked_pages[a] * 4 - s.entries) * 32 + (taken - walked_pages[a]) * 128,
            "axis {a} waste"
        );
    }
    assert_eq!(stats.abuffer.gave_up, 0);
    // Contents: depth, normal (Equation 1's sign trick), diffuse, reflectivity.
    for (axis, texel, e) in &entries {
        let surface = e.surface.expect("the paged layout stores the paper's entry");
        let candidates = &expected[&(*axis, *texel)];
        // A face seen edge-on leaves a row of its fragments in one texel: match the nearest.
        let (_, depth, normal) = candidates
            .iter()
            .filter(|c| c.0 / 2 == e.triangle_id / 2)
            .min_by(|a, b| (a.1 - e.depth as f64).abs().total_cmp(&(b.1 - e.depth as f64).abs()))
            .unwrap();
        assert!((e.depth as f64 - depth).abs() < 1e-3, "depth {} vs {depth}", e.depth);
        let n = Vec3::from(surface.normal).as_dvec3();
        assert!((n - *normal).length() < 1e-3, "normal {n} vs {normal}");
        let material = &scene.materials[scene
            .triangles()
            .nth(e.triangle_id as usize)
            .unwrap()
            .mesh
            .triangle_materials[0] as usize];
        assert_eq!(Vec3::from(surface.diffuse), material.diffuse);
        assert_eq!(surface.reflectivity, material.reflectivity);
    }
    let normal_x = |(_, _, e): &Placed| e.surface.map_or(0.0, |s| s.normal[0]);
    assert!(entries.iter().any(|p| normal_x(p) < 0.0) && entries.iter().any(|p| normal_x(p) > 0.0));
}

/// Dominant mode stores exactly the all-axes fragments whose voxel names their projection.
fn check_modes(name: &str) {
    let gpu = common::gpu();
    let scene = srrt::scene::load(name).unwrap();
    let (n, m) = (64, 256);
    let (full, _, all_pool) = common::build_representation(&gpu, &scene, Scenario::Full, n, m);
    let (selective, states, dominant_pool) = common::build_representation(&gpu, &scene, Scenario::Selective, n, m);
    let (_, all_entries, _) = walk(&all_pool);
    let (_, dominant_entries, _) = walk(&dominant_pool);
    let key = |axis: usize, texel: usize, id: u32| (axis, texel, id);
    let mut expected: Vec<_> = all_entries
        .iter()
        .filter(|(axis, texel, e)| {
            let (u, v) = ((texel % m as usize) as f32 + 0.5, (texel / m as usize) as f32 + 0.5);
            let k = n as f32 / m as f32;
            let cell = (Vec3::new(u, v, e.depth) * k)
                .floor()
                .clamp(Vec3::ZERO, Vec3::splat((n - 1) as f32))
                .as_uvec3();
            dominant_axis(states[voxel_index(from_uvw(cell, *axis), n)]) == *axis
        })
        .map(|(a, t, e)| key(*a, *t, e.triangle_id))
        .collect();
    let mut got: Vec<_> = dominant_entries
        .iter()
        .map(|(a, t, e)| key(*a, *t, e.triangle_id))
        .collect();
    expected.sort();
    got.sort();
    assert_eq!(got.len(), expected.len(), "{name}: dominant entries");
    assert!(
        got == expected,
        "{name}: dominant mode stores exactly the fragments its voxels name"
    );
    assert_eq!(full.abuffer.entries(), all_entries.len() as u64);
    assert_eq!(selective.abuffer.entries(), got.len() as u64);
}

#[test]
fn dominant_mode_keeps_the_fragments_its_voxels_name_sphere() {
    check_modes("sphere");
}

#[test]
fn dominant_mode_keeps_the_fragments_its_voxels_name_teapot() {
    check_modes("teapot");
}

/// Every fragment is one entry in dominant mode and three in all-axes mode, so the entry ratio
/// is exactly a third (the paper's "perfect third", §4.2), axis by axis the same in all-axes.
fn check_third(name: &str) {
    let gpu = common::gpu();
    let scene = srrt::scene::load(name).unwrap();
    let (full, _, _) = common::build_representation(&gpu, &scene, Scenario::Full, 64, 256);
    let (selective, _, _) = common::build_representation(&gpu, &scene, Scenario::Selective, 64, 256);
    let all = [full.abuffer.x.entries, full.abuffer.y.entries, full.abuffer.z.entries];
    let ratio = selective.abuffer.entries() as f64 / full.abuffer.entries() as f64;
    eprintln!("{name}: dominant/all-axes entries {ratio:.4}");
    assert!(
        all[0] > 1000 && all.iter().all(|&e| e == all[0]),
        "{name}: all-axes per axis {all:?}"
    );
    assert_eq!(3 * selective.abuffer.entries(), full.abuffer.entries(), "{name}");
    assert!((0.30..=0.37).contains(&ratio));
}

#[test]
fn dominant_mode_keeps_a_third_of_the_entries_sphere() {
    check_third("sphere");
}

#[test]
fn dominant_mode_keeps_a_third_of_the_entries_teapot() {
    check_third("teapot");
}

/// A tiny pool overflows in the renderer: the frame is re-run with a grown pool and then holds
/// every fragment that a large pool holds.
#[test]
fn overflowing_frame_is_rerun_with_a_grown_pool() {
    let gpu = common::gpu();
    let scene = srrt::scene::load("teapot").unwrap();
    let view = scene.view(None).unwrap();
    let camera = srrt::Camera::new(view, 16, 16, scene.bounds());
    let run = |pages: u32| {
        let settings = srrt::RenderSettings {
            voxels: Some(32),
            abuffer: 128,
            layout: srrt::render::representation::abuffer::AbufferLayout::Paged,
            initial_pool_pages: Some(pages),
            ..srrt::RenderSettings::new(16, 16)
        };
        let mut r = srrt::Renderer::with_settings(&gpu, &scene, settings).unwrap();
        let stats = r.render(&camera, "default", Scenario::Selective).unwrap();
        let (lists, _, _) = walk(
            &r.last_representation()
                .unwrap()
                .abuffers
                .pool()
                .unwrap()
                .read_back(&gpu)
                .unwrap(),
        );
        (stats, lists)
    };
    let (small, small_lists) = run(16);
    let (large, large_lists) = run(1 << 20);
    assert!(small.abuffer.regrowths >= 1, "the tiny pool must have overflowed");
    assert_eq!(small.abuffer.overflow, 0);
    assert_eq!(large.abuffer.regrowths, 0);
    assert_eq!(small.abuffer.entries(), large.abuffer.entries());
    assert_eq!(small_lists, large_lists);
}

/// The packed layout's offsets are the exclusive prefix sum of the CPU rasterization's counts
/// per texel (axis by axis, row by row), and its total is their sum.
#[test]
fn packed_offsets_are_the_prefix_sum_of_cpu_counts() {
    let gpu = common::gpu();
    let scene = common::scene_from_toml(BOXES, Path::new("."));
    let m = 128;
    let layout = srrt::render::representation::abuffer::AbufferLayout::Packed;
    let (stats, _, lists) = common::build_layout(&gpu, &scene, Scenario::Full, (16, m), layout);
    let expected = cpu_abuffers(&scene, m);
    let texels = (m * m) as usize;
    let mut sum = 0u32;
    for t in 0..3 * texels {
        assert_eq!(lists.offsets[t], sum, "texel {t}");
        sum += expected.get(&(t / texels, t % texels)).map_or(0, |v| v.len() as u32);
    }
    assert_eq!(lists.offsets[3 * texels], sum);
    assert!(sum > 3000);
    assert_eq!(stats.abuffer.entries(), sum as u64);
}
