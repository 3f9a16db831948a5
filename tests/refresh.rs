//! `--refresh moving` (the default): a scene in which nothing moves builds its voxels and
//! A-buffers once and keeps them — whatever the camera does — until the mode changes; the kept
//! representation traces what a rebuilt one traces. `--refresh all` rebuilds every frame.

mod common;
use glam::Vec3;
use image::RgbaImage;
use srrt::render::abuffer::AbufferLayout;
use srrt::render::stats::Refresh;
use srrt::scene::{Scene, View};
use srrt::{Camera, FrameStats, RenderSettings, Renderer, Scenario};

const SIZE: (u32, u32) = (160, 90);

fn renderer<'g>(gpu: &'g srrt::Gpu, scene: &Scene, refresh: Refresh, layout: AbufferLayout) -> Renderer<'g> {
    let settings = RenderSettings {
        voxels: Some(32),
        abuffer: 256,
        layout,
        refresh,
        ..RenderSettings::new(SIZE.0, SIZE.1)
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

/// A scene in which something moves is rebuilt whole every frame (for now), and a paged pool
/// that overflowed rebuilds when it regrows (the kept lists would miss fragments).
#[test]
fn what_moves_and_what_overflowed_is_rebuilt() {
    let gpu = common::gpu();
    let scene = srrt::scene::load("sphere-animated").unwrap();
    let triangles = scene.triangle_count() as u64;
    let mut r = renderer(&gpu, &scene, Refresh::Moving, AbufferLayout::Packed);
    let view = scene.view(None).unwrap();
    for t in [0.0, 0.5] {
        r.set_time(t);
        let (_, stats) = frame(&mut r, &scene, &view.at(t), Scenario::Selective);
        assert!(built(&stats, triangles), "t = {t}: a moving scene rebuilds");
    }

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
