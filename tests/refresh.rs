//! `--refresh moving` (the default): a scene in which nothing moves builds its voxels and
//! A-buffers once and keeps them — whatever the camera does — until the mode changes; in a
//! scene in which something moves the static meshes' part is kept and only the moving meshes'
//! rebuilt; the kept representation traces what a rebuilt one traces. `--refresh all` rebuilds
//! every frame.

mod common;
use glam::Vec3;
use image::RgbaImage;
use srrt::render::Refresh;
use srrt::render::representation::abuffer::AbufferLayout;
use srrt::render::representation::grid;
use srrt::scene::{Bounds, Scene, View};
use srrt::{Camera, FrameStats, RenderSettings, Renderer, Scenario};
use std::collections::HashSet;

const SIZE: (u32, u32) = (160, 90);

fn renderer<'g>(gpu: &'g srrt::Gpu, scene: &Scene, refresh: Refresh, layout: AbufferLayout) -> Renderer<'g> {
    sized_renderer(gpu, scene, refresh, layout, SIZE)
}

/// N = 32, M = 256 (8 texels to a voxel), at `(width, height)`.
fn sized_renderer<'g>(
    gpu: &'g srrt::Gpu,
    scene: &Scene,
    refresh: Refresh,
    layout: AbufferLayout,
    (width, height): (u32, u32),
) -> Renderer<'g> {
    let settings = RenderSettings {
        voxels: Some(32),
        abuffer: 256,
        layout,
        refresh,
        ..RenderSettings::new(width, height)
    };
    Renderer::with_settings(gpu, scene, settings).unwrap()
}

fn frame(r: &mut Renderer, scene: &Scene, view: &View, scenario: Scenario) -> (RgbaImage, FrameStats) {
    let camera = Camera::new(view, SIZE.0, SIZE.1, scene.bounds());
    let stats = r.render(&camera, &view.name, scenario).unwrap();
    (r.read_output().unwrap(), stats)
}

fn built(stats: &FrameStats, triangles: u64) -> bool {
    let timed = stats.timings_ms.get("voxels").is_some() && stats.timings_ms.get("abuffers").is_some();
    assert_eq!(timed, stats.refresh.triangles_rasterized > 0, "timings and stats agree");
    match stats.refresh.triangles_rasterized {
        0 => false,
        n => {
            assert_eq!(n, triangles);
            true
        }
    }
}

/// The same static scene in both layouts: built on the first frame only, the camera moving
/// rebuilds nothing, and each frame's image equals that of a renderer that rebuilds every
/// frame; a change of mode (full) rebuilds, and so does the change back.
fn check_static_scene_is_kept(layout: AbufferLayout) {
    let scene = srrt::scene::load("sphere").unwrap();
    let triangles = scene.triangle_count() as u64;
    let gpu = common::gpu();
    let mut kept = renderer(&gpu, &scene, Refresh::Moving, layout);
    let mut rebuilt = renderer(&gpu, &scene, Refresh::All, layout);
    let view = scene.view(None).unwrap().clone();
    let moved = View {
        eye: view.eye + Vec3::new(1.5, 0.5, -0.5),
        ..view.clone()
    };
    let (first, stats) = frame(&mut kept, &scene, &view, Scenario::Selective);
    assert!(built(&stats, triangles), "the first frame builds");
    assert_eq!(stats.refresh.mode, Refresh::Moving);
    assert!(stats.refresh.representation_bytes > 0);
    let (again, stats) = frame(&mut kept, &scene, &view, Scenario::Selective);
    assert!(!built(&stats, triangles), "{layout}: a static frame builds nothing");
    assert!(stats.table2_ms.construction == 0.0 && stats.traced_pixels > 0);
    assert_eq!(again, first, "{layout}: the kept representation gives the same image");
    for (name, v, scenario) in [
        ("moved camera", &moved, Scenario::Selective),
        ("full", &moved, Scenario::Full),
        ("selective again", &view, Scenario::Selective),
    ] {
        let (image, stats) = frame(&mut kept, &scene, v, scenario);
        let (expected, all) = frame(&mut rebuilt, &scene, v, scenario);
        assert!(built(&all, triangles), "--refresh all rebuilds every frame");
        assert_eq!(
            built(&stats, triangles),
            name != "moved camera",
            "{layout}, {name}: a mode change rebuilds"
        );
        assert_eq!(stats.abuffer.entries(), all.abuffer.entries(), "{layout}, {name}");
        assert_eq!(image, expected, "{layout}, {name}: kept and rebuilt trace the same");
    }
}

#[test]
fn a_static_scene_is_built_once_packed() {
    check_static_scene_is_kept(AbufferLayout::Packed);
}

#[test]
fn a_static_scene_is_built_once_paged() {
    check_static_scene_is_kept(AbufferLayout::Paged);
}

/// A moving scene, 10 frames over more than a whole period of its motion (the moon orbits
/// away and comes back; the teapot turns), `--refresh moving` beside `--refresh all`: the first
/// frame builds everything, every later one only the moving meshes' triangles; the static
/// geometry's entries are exactly those of the full rebuild, the filled voxels the same, every
/// stored fragment of a moving mesh lies where that mesh is now (nothing stale of where it
/// was), and the images differ on at most 0.01% of the pixels.
/// The occupancy level the trace skips empty space by: each brick of 4³ voxels says whether
/// any of its voxels is filled (bit 0) and whether any holds moving fragments (bit 1), as the
/// states read back say, the last brick of a side included.
fn check_bricks(states: &[u32], bricks: &[u32], n: usize, what: &str) {
    let nb = n.div_ceil(4);
    assert_eq!(bricks.len(), nb * nb * nb, "{what}: bricks");
    let mut expected = vec![0u32; bricks.len()];
    for (i, &state) in states.iter().enumerate() {
        let (x, y, z) = (i % n, i / n % n, i / (n * n));
        let brick = (z / 4 * nb + y / 4) * nb + x / 4;
        expected[brick] |= (state >> 24 > 0) as u32 | (grid::holds_moving_fragments(state) as u32) << 1;
    }
    assert_eq!(bricks, expected, "{what}: the occupancy level");
    assert!(
        bricks.contains(&0) && bricks.iter().any(|&b| b & 1 == 1),
        "{what}: empty and filled bricks"
    );
}

fn check_moving_scene(name: &str, layout: AbufferLayout, frames: u32) {
    let gpu = common::gpu();
    let scene = srrt::scene::load(name).unwrap();
    let moving_ids: HashSet<u32> = scene
        .triangles()
        .filter(|t| t.mesh.motion.is_some())
        .map(|t| t.id)
        .collect();
    let (all_triangles, moving_triangles) = (scene.triangle_count() as u64, moving_ids.len() as u64);
    assert!(moving_triangles > 0 && moving_triangles < all_triangles);
    let size = (320, 180);
    let make = |refresh| sized_renderer(&gpu, &scene, refresh, layout, size);
    let (mut moving, mut all) = (make(Refresh::Moving), make(Refresh::All));
    assert_eq!(moving.scene_box(), all.scene_box(), "one box, which holds every motion");
    let view = scene.view(None).unwrap().at(0.0);
    let camera = Camera::new(&view, size.0, size.1, scene.bounds_at(0.0));
    let mut worst = 0;
    let mut first_fixed = None;
    for i in 0..frames {
        let t = i as f32 * 0.73;
        let shoot = |r: &mut Renderer| {
            r.set_time(t);
            let stats = r.render(&camera, &view.name, Scenario::Selective).unwrap();
            (r.read_output().unwrap(), stats)
        };
        let ((image, stats), (expected, full)) = (shoot(&mut moving), shoot(&mut all));
        let what = format!("{name}, {layout}, frame {i} (t = {t})");
        assert_eq!(
            full.refresh.triangles_rasterized, all_triangles,
            "{what}: all rebuilds all"
        );
        let rebuilt = if i == 0 { all_triangles } else { moving_triangles };
        assert_eq!(stats.refresh.triangles_rasterized, rebuilt, "{what}");
        assert_eq!(stats.refresh.kept_triangles, all_triangles - rebuilt, "{what}");
        assert_eq!(stats.abuffer.entries(), full.abuffer.entries(), "{what}: entries");
        assert_eq!(stats.abuffer.gave_up + stats.abuffer.overflow, 0, "{what}");
        assert_eq!(stats.voxels.filled, full.voxels.filled, "{what}: filled voxels");

        let states = |r: &Renderer| r.last_representation().unwrap().voxels.read_states(r.gpu()).unwrap();
        let (kept_states, rebuilt_states) = (states(&moving), states(&all));
        for r in [&moving, &all] {
            let voxels = &r.last_representation().unwrap().voxels;
            check_bricks(&states(r), &voxels.read_bricks(r.gpu()).unwrap(), 32, &what);
        }
        let filled = |s: &[u32]| s.iter().map(|s| s >> 24 > 0).collect::<Vec<_>>();
        assert!(
            filled(&kept_states) == filled(&rebuilt_states),
            "{what}: the same voxels filled"
        );
        // Where they differ (the average |normal|): voxels of static and moving fragments, whose
        // state the static meshes' alone gives under --refresh moving.
        let frozen = scene.at(t);
        let now = Bounds::union(
            frozen
                .meshes
                .iter()
                .zip(&scene.meshes)
                .filter(|(_, m)| m.motion.is_some())
                .map(|(f, _)| f.bounds()),
        );
        let b = moving.scene_box();
        let voxel = b.size / 32.0;
        let near_now =
            |p: Vec3, margin: f32| (p - now.min).min_element() >= -margin && (now.max - p).min_element() >= -margin;
        let mixed: HashSet<[u32; 3]> = (0..kept_states.len())
            .filter(|&i| kept_states[i] != rebuilt_states[i])
            .map(|i| [i as u32 % 32, i as u32 / 32 % 32, i as u32 / 1024])
            .collect();
        for v in &mixed {
            let centre = b.min + (glam::UVec3::from_array(*v).as_vec3() + 0.5) * voxel;
            assert!(
                near_now(centre, voxel),
                "{what}: voxel {v:?} differs away from the moving meshes"
            );
        }
        let (kept, rebuilt) = (stored(&moving, &moving_ids), stored(&all, &moving_ids));
        assert_eq!(
            kept.moving.len(),
            rebuilt.moving.len(),
            "{what}: the moving meshes' entries"
        );
        // The voxels the trace walks the moving lists through: every one a moving fragment is in.
        for e in &kept.moving {
            let [x, y, z] = e.voxel.map(|c| c as usize);
            let state = kept_states[(z * 32 + y) * 32 + x];
            assert!(
                grid::holds_moving_fragments(state),
                "{what}: voxel {:?} unmarked",
                e.voxel
            );
        }
        assert!(
            !rebuilt_states.iter().any(|&s| grid::holds_moving_fragments(s)),
            "{what}"
        );
        // The static geometry's entries: those of the full rebuild but in those voxels, and
        // never changed after the first frame.
        let apart = |s: &Stored| -> Vec<(usize, usize, u32)> {
            s.fixed
                .iter()
                .filter(|e| !mixed.contains(&e.voxel))
                .map(|e| (e.axis, e.texel, e.triangle))
                .collect()
        };
        assert!(
            apart(&kept) == apart(&rebuilt),
            "{what}: the static geometry's entries outside the mixed voxels"
        );
        let fixed: Vec<_> = kept.fixed.iter().map(|e| (e.axis, e.texel, e.triangle)).collect();
        match &first_fixed {
            None => first_fixed = Some(fixed),
            Some(first) => assert!(first == &fixed, "{what}: the kept static entries changed"),
        }
        eprintln!(
            "{what}: {} of {} static entries in {} mixed voxels",
            kept.fixed.len() - apart(&kept).len(),
            kept.fixed.len(),
            mixed.len()
        );
        // Every moving fragment where the moving meshes are now (two texels around).
        let texel = b.size / 256.0;
        let stale: Vec<_> = kept
            .moving
            .iter()
            .filter(|e| {
                let (u, v) = ((e.texel % 256) as f32 + 0.5, (e.texel / 256) as f32 + 0.5);
                !near_now(
                    b.min + grid::from_uvw(Vec3::new(u, v, e.depth), e.axis) * texel,
                    2.0 * texel,
                )
            })
            .collect();
        assert!(
            stale.is_empty(),
            "{what}: {} of {} moving entries lie where the mesh is not: {:?}",
            stale.len(),
            kept.moving.len(),
            &stale[..stale.len().min(3)]
        );

        let differing = image.pixels().zip(expected.pixels()).filter(|(a, b)| a != b).count();
        worst = worst.max(differing);
        let bound = (size.0 * size.1) as usize / 10_000;
        assert!(
            differing <= bound,
            "{what}: {differing} pixels differ from --refresh all (bound {bound})"
        );
    }
    eprintln!("{name}, {layout}: at most {worst} pixels differ from --refresh all");
}

/// One stored fragment: its projection, texel, depth (texels), triangle and voxel.
#[derive(Debug)]
struct Fragment {
    axis: usize,
    texel: usize,
    depth: f32,
    triangle: u32,
    voxel: [u32; 3],
}

/// What the A-buffers (M = 256 over N = 32 voxels) store: the moving meshes' fragments and the
/// static ones', each sorted.
struct Stored {
    moving: Vec<Fragment>,
    fixed: Vec<Fragment>,
}

fn stored(r: &Renderer, moving_ids: &HashSet<u32>) -> Stored {
    let lists = r.last_representation().unwrap().abuffers.read_back(r.gpu()).unwrap();
    let texels = lists.texels_per_axis as usize;
    let mut s = Stored {
        moving: Vec::new(),
        fixed: Vec::new(),
    };
    for t in 0..3 * texels {
        let (axis, texel) = (t / texels, t % texels);
        for e in lists.list(t) {
            // 8 texels to a voxel.
            let uvw = glam::UVec3::new(
                (texel % 256) as u32 / 8,
                (texel / 256) as u32 / 8,
                (e.depth / 8.0) as u32,
            );
            let f = Fragment {
                axis,
                texel,
                depth: e.depth,
                triangle: e.triangle_id,
                voxel: grid::from_uvw(uvw, axis).to_array(),
            };
            match moving_ids.contains(&e.triangle_id) {
                true => s.moving.push(f),
                false => s.fixed.push(f),
            }
        }
    }
    let key = |f: &Fragment| (f.axis, f.texel, f.triangle, f.depth.to_bits());
    s.moving.sort_by_key(key);
    s.fixed.sort_by_key(key);
    s
}

#[test]
fn only_what_moves_is_rebuilt_packed() {
    check_moving_scene("sphere-animated", AbufferLayout::Packed, 10);
    check_moving_scene("teapot-animated", AbufferLayout::Packed, 10);
}

#[test]
fn only_what_moves_is_rebuilt_paged() {
    check_moving_scene("sphere-animated", AbufferLayout::Paged, 10);
    check_moving_scene("teapot-animated", AbufferLayout::Paged, 10);
}

/// A paged pool that overflowed rebuilds when it regrows (the kept lists would miss
/// fragments).
#[test]
fn what_overflowed_is_rebuilt() {
    let gpu = common::gpu();
    let scene = srrt::scene::load("sphere").unwrap();
    let settings = RenderSettings {
        voxels: Some(32),
        abuffer: 256,
        layout: AbufferLayout::Paged,
        initial_pool_pages: Some(64),
        ..RenderSettings::new(SIZE.0, SIZE.1)
    };
    let mut small = Renderer::with_settings(&gpu, &scene, settings).unwrap();
    let view = scene.view(None).unwrap();
    let (first, stats) = frame(&mut small, &scene, view, Scenario::Selective);
    assert!(
        stats.abuffer.regrowths > 0 && stats.abuffer.overflow == 0,
        "{:?}",
        stats.abuffer
    );
    let (again, stats) = frame(&mut small, &scene, view, Scenario::Selective);
    assert!(!built(&stats, scene.triangle_count() as u64) && stats.abuffer.regrowths == 0);
    assert_eq!(again, first);
}

/// At M = 512 a row of texels is two of the packed scan's workgroups of 256, so the box the
/// moving meshes' lists are scanned, sorted and indexed over cuts rows between workgroups (at
/// M = 256 every workgroup is a whole row): the kept static entries stay as they were and the
/// image is the one a full rebuild gives, frame after frame.
#[test]
fn only_what_moves_is_rebuilt_packed_rows_longer_than_a_workgroup() {
    let gpu = common::gpu();
    let scene = srrt::scene::load("sphere-animated").unwrap();
    let moving_ids: HashSet<u32> = scene
        .triangles()
        .filter(|t| t.mesh.motion.is_some())
        .map(|t| t.id)
        .collect();
    let make = |refresh| {
        let settings = RenderSettings {
            voxels: Some(32),
            abuffer: 512,
            layout: AbufferLayout::Packed,
            refresh,
            ..RenderSettings::new(SIZE.0, SIZE.1)
        };
        Renderer::with_settings(&gpu, &scene, settings).unwrap()
    };
    let (mut moving, mut all) = (make(Refresh::Moving), make(Refresh::All));
    let view = scene.view(None).unwrap().at(0.0);
    let camera = Camera::new(&view, SIZE.0, SIZE.1, scene.bounds_at(0.0));
    // Per texel, the static meshes' entries (depth bits, triangle), in stored order.
    let static_entries = |r: &Renderer| {
        let lists = r.last_representation().unwrap().abuffers.read_back(r.gpu()).unwrap();
        (0..lists.offsets.len() - 1)
            .map(|t| {
                lists
                    .list(t)
                    .iter()
                    .filter(|e| !moving_ids.contains(&e.triangle_id))
                    .map(|e| (e.depth.to_bits(), e.triangle_id))
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>()
    };
    let mut first = None;
    for i in 0..4 {
        let t = i as f32 * 0.73;
        let shoot = |r: &mut Renderer| {
            r.set_time(t);
            let stats = r.render(&camera, &view.name, Scenario::Selective).unwrap();
            assert_eq!(stats.abuffer.overflow, 0, "frame {i}");
            r.read_output().unwrap()
        };
        let (image, expected) = (shoot(&mut moving), shoot(&mut all));
        assert!(image == expected, "frame {i} (t = {t}): the image of a full rebuild");
        let kept = static_entries(&moving);
        match &first {
            None => first = Some(kept),
            Some(first) => assert!(first == &kept, "frame {i}: the kept static entries changed"),
        }
    }
}
