//! Moving scenes: frames are deterministic, the reflections follow what moves (checked against
//! the reference at two times), and between frames only the moving object's A-buffer entries
//! change.

mod common;
use image::RgbImage;
use srrt::scene::Scene;
use srrt::{Camera, FrameStats, RenderSettings, Renderer, Scenario};

fn renderer<'g>(gpu: &'g srrt::Gpu, scene: &Scene, (w, h): (u32, u32), m: u32) -> Renderer<'g> {
    let settings = RenderSettings {
        abuffer: m,
        ..RenderSettings::new(w, h)
    };
    Renderer::with_settings(gpu, scene, settings).unwrap()
}

/// Renders the scene's default view at `t` seconds.
fn frame(r: &mut Renderer, scene: &Scene, t: f32, scenario: Scenario) -> (RgbImage, FrameStats) {
    r.set_time(t);
    let view = scene.view(None).unwrap();
    let camera = Camera::new(&view.at(t), r.width(), r.height(), scene.bounds_at(t));
    let stats = r.render(&camera, &view.name, scenario).unwrap();
    let image = image::DynamicImage::ImageRgba8(r.read_output().unwrap()).to_rgb8();
    (image, stats)
}

#[test]
fn a_frame_sequence_is_deterministic() {
    let gpu = common::gpu();
    let scene = srrt::scene::load("sphere-animated").unwrap();
    let run = || {
        let mut r = renderer(&gpu, &scene, (160, 90), 256);
        [0.0, 0.5, 1.0].map(|t| frame(&mut r, &scene, t, Scenario::Selective))
    };
    let (a, b) = (run(), run());
    for (i, ((ia, sa), (ib, sb))) in a.iter().zip(&b).enumerate() {
        assert!(ia == ib, "frame {i}: the images differ");
        // The entries, not the pages: a page taken by an append that lost a race, and the
        // pool's growth after an overflowed first frame, depend on the order of arrival.
        let lists = |s: &FrameStats| [s.abuffer.x.entries, s.abuffer.y.entries, s.abuffer.z.entries];
        assert_eq!(lists(sa), lists(sb), "frame {i}");
        assert_eq!(sa.abuffer.overflow, sb.abuffer.overflow);
        assert_eq!(sa.voxels, sb.voxels, "frame {i}");
        assert_eq!(
            (sa.reflective_pixels, sa.traced_pixels),
            (sb.reflective_pixels, sb.traced_pixels)
        );
    }
    assert!(a[0].0 != a[2].0, "the scene moves between frames");
}

/// The ground truth at `t`: the reference tracer on the scene frozen at that time.
fn reference(scene: &Scene, t: f32, (w, h): (u32, u32)) -> RgbImage {
    let frozen = scene.at(t);
    let settings = srrt::reference::ReferenceSettings {
        width: w,
        height: h,
        spp: 1,
        antialias: false,
        bounces: 1,
    };
    srrt::reference::render(&frozen, frozen.view(None).unwrap(), &settings, false).unwrap()
}

#[test]
fn motion_is_reflected_as_the_reference_sees_it() {
    let gpu = common::gpu();
    let scene = srrt::scene::load("sphere-animated").unwrap();
    let size = (480, 270);
    let mut r = renderer(&gpu, &scene, size, 1024);
    // The moon to the right of the mirror, then in front of it on the right, lower.
    let times = [0.0, 5.25];
    let shots = times.map(|t| {
        let (image, _) = frame(&mut r, &scene, t, Scenario::Selective);
        let mask = r.read_gbuffer().unwrap().reflective_mask();
        (image, mask, reference(&scene, t, size))
    });
    for (i, (image, mask, truth)) in shots.iter().enumerate() {
        let (all, _) = srrt::metrics::compare(truth, image, None).unwrap();
        let (mirror, _) = srrt::metrics::compare(truth, image, Some(mask)).unwrap();
        // The other time's ground truth: the moon (and its reflection) elsewhere.
        let other = &shots[1 - i].2;
        let (stale, _) = srrt::metrics::compare(other, image, Some(mask)).unwrap();
        eprintln!(
            "t = {}: all {all}\nmirror {mirror}\nagainst the other time, mirror {stale}",
            times[i]
        );
        assert!(all.perceptible_percent <= 0.55, "t = {}: {all}", times[i]);
        assert!(
            stale.perceptible > 3 * mirror.perceptible.max(25),
            "t = {}: the reflection must show where the moon is now ({} vs {} perceptible mirror pixels)",
            times[i],
            mirror.perceptible,
            stale.perceptible
        );
    }
}

/// (texel, triangle id) of each stored fragment, sorted.
type Stored = Vec<(usize, u32)>;

/// Per axis, the A-buffers' fragments split into the moving object's and the rest.
fn entries(r: &Renderer, moving: &std::ops::Range<u32>) -> [(Stored, Stored); 3] {
    let rep = r.last_representation().unwrap();
    let lists = rep.abuffers.read_back(r.gpu()).unwrap();
    let texels = lists.texels_per_axis as usize;
    std::array::from_fn(|axis| {
        let (mut moved, mut rest) = (Vec::new(), Vec::new());
        for texel in 0..texels {
            for e in lists.list(axis * texels + texel) {
                let pair = (texel, e.triangle_id);
                if moving.contains(&e.triangle_id) {
                    moved.push(pair);
                } else {
                    rest.push(pair);
                }
            }
        }
        moved.sort_unstable();
        rest.sort_unstable();
        (moved, rest)
    })
}

#[test]
fn between_frames_only_the_moving_objects_entries_change() {
    let gpu = common::gpu();
    let scene = srrt::scene::load("sphere-animated").unwrap();
    let ids: Vec<u32> = scene
        .triangles()
        .filter(|t| t.mesh.motion.is_some())
        .map(|t| t.id)
        .collect();
    let moving = ids[0]..ids[ids.len() - 1] + 1;
    assert_eq!(ids.len(), moving.len(), "the moon's triangles are numbered together");
    let mut r = renderer(&gpu, &scene, (160, 90), 256);
    for scenario in [Scenario::Full, Scenario::Selective] {
        frame(&mut r, &scene, 0.0, scenario);
        let before = entries(&r, &moving);
        frame(&mut r, &scene, 2.0, scenario);
        let after = entries(&r, &moving);
        let mut moon = [0, 0];
        for axis in 0..3 {
            assert!(
                before[axis].1 == after[axis].1,
                "{scenario}, axis {axis}: the static geometry's entries changed ({} → {})",
                before[axis].1.len(),
                after[axis].1.len()
            );
            moon[0] += before[axis].0.len();
            moon[1] += after[axis].0.len();
            if scenario == Scenario::Full {
                assert!(before[axis].0 != after[axis].0, "axis {axis}: the moon moved");
            }
        }
        assert!(
            moon[0] > 100 && moon[1] > 100,
            "{scenario}: the moon is stored: {moon:?}"
        );
    }
}
