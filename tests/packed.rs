//! The packed A-buffers hold exactly the paged lists' entries, per texel, sorted by depth; the
//! voxel grid does not depend on the order fragments arrive in; and the two layouts render the
//! same images.

mod common;
use glam::{Vec2, Vec3};
use srrt::Scenario;
use srrt::render::representation::abuffer::AbufferLayout;
use srrt::render::representation::packed::{AbufferReadback, LongSort};
use srrt::scene::{Mesh, Scene};

/// A soup of `count` random triangles (fixed seed) with the sphere scene's materials and view.
fn random_scene(seed: u64, count: usize) -> Scene {
    let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut scene = srrt::scene::load("sphere").unwrap();
    let mut mesh = Mesh {
        name: "soup".into(),
        positions: Vec::new(),
        normals: Vec::new(),
        uvs: Vec::new(),
        triangles: Vec::new(),
        triangle_materials: Vec::new(),
        motion: None,
    };
    for t in 0..count as u32 {
        let centre = Vec3::new(next(), next(), next()) * 2.0 - 1.0;
        let size = 0.05 + 0.3 * next();
        let corners: Vec<Vec3> = (0..3)
            .map(|_| centre + (Vec3::new(next(), next(), next()) - 0.5) * size)
            .collect();
        let n = (corners[1] - corners[0])
            .cross(corners[2] - corners[0])
            .normalize_or_zero();
        for p in corners {
            mesh.positions.push(p);
            mesh.normals.push(if n == Vec3::ZERO { Vec3::Z } else { n });
            mesh.uvs.push(Vec2::ZERO);
        }
        mesh.triangles.push([3 * t, 3 * t + 1, 3 * t + 2]);
        mesh.triangle_materials.push(0);
    }
    scene.meshes = vec![mesh];
    scene.name = format!("soup{seed}");
    scene
}

/// Each texel's entries as sorted (depth bits, triangle) pairs (a multiset): what the packed
/// layout's lean entries hold of the paged layout's.
fn multiset(lists: &AbufferReadback, texel: usize) -> Vec<(u32, u32)> {
    let mut keys: Vec<(u32, u32)> = lists.list(texel).iter().map(|e| e.key()).collect();
    keys.sort();
    keys
}

/// Returns the longest list seen.
fn check_same_entries(scene: &Scene, sizes: (u32, u32), long_sort: LongSort) -> u32 {
    let gpu = common::gpu();
    let mut longest = 0;
    for scenario in [Scenario::Full, Scenario::Selective] {
        let (paged_stats, paged_states, paged) =
            common::build_layout(&gpu, scene, scenario, sizes, AbufferLayout::Paged);
        let (packed_stats, packed_states, packed) =
            common::build_layout_with(&gpu, scene, scenario, sizes, AbufferLayout::Packed, Some(long_sort));
        let label = format!("{} {scenario} ({long_sort:?})", scene.name);
        assert_eq!(paged_states, packed_states, "{label}: the same voxels");
        let texels = 3 * packed.texels_per_axis as usize;
        assert_eq!(packed.offsets.len(), texels + 1);
        assert_eq!(packed.offsets[0], 0);
        let mut nonempty = 0;
        for t in 0..texels {
            // The offsets are the prefix sum of the paged lists' lengths.
            assert_eq!(packed.len(t), paged.len(t), "{label}: texel {t} count");
            let list = packed.list(t);
            assert!(
                list.windows(2)
                    .all(|w| (w[0].depth, w[0].triangle_id) <= (w[1].depth, w[1].triangle_id)),
                "{label}: texel {t} sorted by depth, then triangle"
            );
            assert_eq!(multiset(&packed, t), multiset(&paged, t), "{label}: texel {t} entries");
            nonempty += !list.is_empty() as usize;
            longest = longest.max(list.len() as u32);
        }
        assert!(nonempty > 100, "{label}: {nonempty} texels hold entries");
        let axes = |s: &srrt::FrameStats| [s.abuffer.x.clone(), s.abuffer.y.clone(), s.abuffer.z.clone()];
        for (a, (pk, pg)) in axes(&packed_stats).iter().zip(axes(&paged_stats)).enumerate() {
            assert_eq!(pk.entries, pg.entries, "{label}: axis {a} entries");
            assert_eq!(pk.waste_bytes, 0, "{label}: axis {a} waste");
            assert_eq!(pk.allocated_bytes, pk.entries * 8, "{label}: axis {a} bytes");
            assert_eq!(pg.used_bytes, pg.entries * 32, "{label}: axis {a} paged bytes");
        }
        assert_eq!(
            (packed_stats.abuffer.entry_bytes, paged_stats.abuffer.entry_bytes),
            (8, 32)
        );
        assert!(
            packed.entries.iter().all(|e| e.surface.is_none()),
            "{label}: lean entries"
        );
        assert!(
            paged.entries.iter().all(|e| e.surface.is_some()),
            "{label}: the paper's entries"
        );
        assert_eq!(packed_stats.abuffer.layout, AbufferLayout::Packed);
        assert_eq!((packed_stats.abuffer.overflow, packed_stats.abuffer.gave_up), (0, 0));
        assert_eq!(packed_stats.abuffer.pool_bytes, packed_stats.abuffer.entries() * 8);
        // Between frames the lists' index stays — two words per 32 texels, and a word per texel
        // holding entries and one more per 32 texels holding any — while the build's offsets
        // (3·M² + 1 words) and sort queue are let go, leaving the smallest buffers (16 bytes).
        let blocks = texels.div_ceil(32);
        let filled_blocks = (0..blocks)
            .filter(|b| (32 * b..(32 * b + 32).min(texels)).any(|t| packed.len(t) > 0))
            .count();
        let index_words = 2 * blocks + nonempty + filled_blocks;
        assert_eq!(packed_stats.abuffer.offsets_bytes, index_words as u64 * 4 + 16 + 16);
    }
    longest
}

#[test]
fn packed_holds_the_paged_entries_sorted_random_scenes() {
    for seed in 1..=3 {
        check_same_entries(&random_scene(seed, 40 * seed as usize), (16, 64), LongSort::Invocation);
    }
}

/// Both ways of sorting long lists (more than 64 entries: a surface seen edge-on at M = 128).
#[test]
fn packed_holds_the_paged_entries_sorted_teapot() {
    let teapot = srrt::scene::load("teapot").unwrap();
    for long_sort in [LongSort::Invocation, LongSort::Workgroup] {
        let longest = check_same_entries(&teapot, (32, 128), long_sort);
        assert!(longest > 64, "{long_sort:?}: the longest list holds {longest} entries");
    }
}

/// Dominant mode stores a third of all-axes mode's entries, which are the same on every axis.
#[test]
fn packed_dominant_mode_keeps_a_third() {
    let gpu = common::gpu();
    let scene = srrt::scene::load("sphere").unwrap();
    let build = |scenario| common::build_layout(&gpu, &scene, scenario, (64, 256), AbufferLayout::Packed).0;
    let (full, selective) = (build(Scenario::Full), build(Scenario::Selective));
    let all = [full.abuffer.x.entries, full.abuffer.y.entries, full.abuffer.z.entries];
    assert!(all[0] > 1000 && all.iter().all(|&e| e == all[0]), "{all:?}");
    assert_eq!(3 * selective.abuffer.entries(), full.abuffer.entries());
    assert_eq!(3 * selective.abuffer.pool_bytes, full.abuffer.pool_bytes);
}

/// The scene with its triangles in the reverse order (meshes reversed, and each mesh's
/// triangles): the same surfaces, rasterized in another order.
fn reversed(scene: &Scene) -> Scene {
    let mut r = scene.clone();
    r.meshes.reverse();
    for m in &mut r.meshes {
        m.triangles.reverse();
        m.triangle_materials.reverse();
    }
    r
}

/// The voxels' averages are exact sums: the grid is the same bit for bit whatever order the
/// fragments arrive in (here: the triangles reversed), in two builds, and in full and selective.
#[test]
fn voxel_grids_do_not_depend_on_fragment_order() {
    let gpu = common::gpu();
    for name in ["sphere", "teapot"] {
        let scene = srrt::scene::load(name).unwrap();
        let build =
            |scene: &Scene, scenario| common::build_layout(&gpu, scene, scenario, (64, 64), AbufferLayout::Packed).1;
        let states = build(&scene, Scenario::Selective);
        assert!(
            states.iter().filter(|&&s| s != 0).count() > 1000,
            "{name}: filled voxels"
        );
        assert_eq!(states, build(&scene, Scenario::Selective), "{name}: two builds");
        assert_eq!(states, build(&scene, Scenario::Full), "{name}: full vs selective");
        assert_eq!(
            states,
            build(&reversed(&scene), Scenario::Selective),
            "{name}: reversed order"
        );
    }
}

/// Packed and paged trace the same surfaces: their images differ on at most 0.01% of the
/// pixels (ties between entries at the same distance may resolve differently).
fn check_images(name: &str, scenarios: &[Scenario]) {
    let gpu = common::gpu();
    let scene = srrt::scene::load(name).unwrap();
    let view = scene.view(None).unwrap();
    let (w, h) = (480, 270);
    let camera = srrt::Camera::new(view, w, h, scene.bounds());
    for &scenario in scenarios {
        let render = |layout| {
            let settings = srrt::RenderSettings {
                abuffer: 512,
                layout,
                ..srrt::RenderSettings::new(w, h)
            };
            let mut r = srrt::Renderer::with_settings(&gpu, &scene, settings).unwrap();
            let stats = r.render(&camera, &view.name, scenario).unwrap();
            (stats, r.read_output().unwrap())
        };
        let (paged_stats, paged) = render(AbufferLayout::Paged);
        let (packed_stats, packed) = render(AbufferLayout::Packed);
        let differing = paged
            .pixels()
            .zip(packed.pixels())
            .filter(|(a, b)| a.0.iter().zip(b.0.iter()).any(|(x, y)| x.abs_diff(*y) > 1))
            .count();
        let percent = 100.0 * differing as f64 / (w * h) as f64;
        eprintln!(
            "{name} {scenario}: {differing} pixels differ ({percent:.4}%)\n  paged:  {}\n  packed: {}",
            paged_stats.trace.summary(paged_stats.traced_pixels),
            packed_stats.trace.summary(packed_stats.traced_pixels)
        );
        assert!(paged_stats.traced_pixels > 1000);
        assert!(percent <= 0.01, "{name} {scenario}: {percent:.4}% of the pixels differ");
        // The packed search reads fewer entries for the same hits.
        assert!(packed_stats.trace.entries_loaded < paged_stats.trace.entries_loaded);
        assert!(packed_stats.trace.entries_in_window > 0);
        assert_eq!(packed_stats.traced_pixels, paged_stats.traced_pixels);
    }
}

#[test]
fn packed_and_paged_render_the_same_sphere() {
    check_images("sphere", &[Scenario::Full, Scenario::Selective]);
}

#[test]
fn packed_and_paged_render_the_same_teapot() {
    check_images("teapot", &[Scenario::Full, Scenario::Selective]);
}

#[test]
fn packed_and_paged_render_the_same_sponza() {
    if common::sponza_dir().is_none() {
        return;
    }
    check_images("sponza", &[Scenario::Selective]);
}
