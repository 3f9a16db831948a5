//! Glossy reflections (glTF's rough surfaces): rays drawn from the GGX lobe, the denoiser, and
//! both against the reference, which traces the same model by Monte Carlo — on the built-in
//! `glossy` scene (a grid of dielectric and metal balls of every roughness over a polished
//! metal floor).

mod common;
use srrt::render::ggx::is_glossy;
use srrt::{Camera, RenderSettings, Renderer, Scenario, Scene};

const SIZE: (u32, u32) = (320, 180);

/// The convergence test's image size: 320×180, or `SRRT_GLOSSY_SIZE` (e.g. `960x540`, the
/// issue's; the 1024-sample reference then takes minutes).
fn size() -> (u32, u32) {
    let given = std::env::var("SRRT_GLOSSY_SIZE").ok();
    let parsed = given
        .as_deref()
        .and_then(|s| s.split_once('x'))
        .map(|(w, h)| (w.parse(), h.parse()));
    match parsed {
        Some((Ok(w), Ok(h))) => (w, h),
        _ => SIZE,
    }
}

/// The glossy pixels of the last frame, from its G-buffer (a glTF material, rough beyond a
/// mirror), as white in a mask.
fn glossy_mask(scene: &Scene, r: &Renderer) -> image::GrayImage {
    let g = r.read_gbuffer().unwrap();
    let glossy = (0..g.position_id.len()).map(|i| {
        let material = &scene.materials[g.normal_material[i][3] as usize];
        g.position_id[i][3] >= 0.0 && material.fresnel && is_glossy(g.reflectance[i][3])
    });
    let pixels = glossy.map(|on| if on { 255 } else { 0 }).collect();
    image::GrayImage::from_raw(r.width(), r.height(), pixels).unwrap()
}

fn rgb(r: &Renderer) -> image::RgbImage {
    image::DynamicImage::ImageRgba8(r.read_output().unwrap()).to_rgb8()
}

/// FLIP over the glossy pixels against 1024 samples a pixel: one ray per pixel and no denoiser
/// is noise; the denoiser's first frame is better, and a static camera's frames converge
/// further as the temporal pass accumulates them.
#[test]
fn glossy_reflections_converge_to_the_monte_carlo_reference() {
    let (width, height) = size();
    let scene = srrt::scene::load("glossy").unwrap();
    let view = scene.view(None).unwrap();
    let camera = Camera::new(view, width, height, scene.bounds());
    let settings = srrt::reference::ReferenceSettings {
        width,
        height,
        spp: 1024,
        antialias: false,
        bounces: 1,
    };
    let reference = srrt::reference::render(&scene, view, &settings, false).unwrap();
    let gpu = common::gpu();
    let frame = |denoise: bool, frames: u32| {
        let settings = RenderSettings {
            denoise,
            ..RenderSettings::new(width, height)
        };
        let mut r = Renderer::with_settings(&gpu, &scene, settings).unwrap();
        for _ in 0..frames {
            r.render(&camera, &view.name, Scenario::Bvh).unwrap();
        }
        let mask = glossy_mask(&scene, &r);
        let (glossy, _) = srrt::metrics::compare(&reference, &rgb(&r), Some(&mask)).unwrap();
        let (whole, _) = srrt::metrics::compare(&reference, &rgb(&r), None).unwrap();
        eprintln!(
            "{width}×{height}, denoise {denoise}, {frames} frame(s): FLIP {:.4} over the glossy pixels ({:.1}% of the \
             image), {:.4} over the image",
            glossy.flip_mean,
            100.0 * glossy.pixels as f64 / whole.pixels as f64,
            whole.flip_mean
        );
        glossy.flip_mean
    };
    let raw = frame(false, 1);
    let first = frame(true, 1);
    let sixteen = frame(true, 16);
    // Measured (BENCHMARKS.md, "Glossy reflections"): 320×180 0.075 → 0.065 → 0.029; 960×540
    // 0.071 → 0.051 → 0.026 (the targets there: 0.05 and 0.02).
    assert!(
        first < 0.9 * raw,
        "the denoiser ({first}) is hardly better than the noise ({raw})"
    );
    assert!(
        sixteen < 0.6 * first,
        "16 frames ({sixteen}) are hardly better than one ({first})"
    );
    assert!(
        first <= 0.07 && sixteen <= 0.035,
        "FLIP {first} (one frame), {sixteen} (16 frames)"
    );
}

/// `glossy_pixels` counts the glossy pixels the G-buffer holds, and `trace.glossy_rays` is
/// `--glossy-rays` rays at each (every glossy pixel is reflective: all are traced).
#[test]
fn glossy_pixels_trace_their_glossy_rays() {
    let scene = srrt::scene::load("glossy").unwrap();
    let view = scene.view(None).unwrap();
    let camera = Camera::new(view, SIZE.0, SIZE.1, scene.bounds());
    let gpu = common::gpu();
    for rays in [1, 3] {
        let settings = RenderSettings {
            glossy_rays: rays,
            ..RenderSettings::new(SIZE.0, SIZE.1)
        };
        let mut r = Renderer::with_settings(&gpu, &scene, settings).unwrap();
        let stats = r.render(&camera, &view.name, Scenario::Bvh).unwrap();
        let counted = glossy_mask(&scene, &r).pixels().filter(|p| p.0[0] == 255).count() as u64;
        assert!(counted > 5000, "{counted} glossy pixels");
        assert_eq!(stats.glossy_pixels, counted);
        assert_eq!(stats.trace.glossy_rays, counted * rays as u64);
        assert!(stats.reflective_pixels > counted && stats.traced_pixels == stats.reflective_pixels);
        assert!(stats.timings_ms.get("denoise").is_some(), "{:?}", stats.timings_ms);
    }
}

/// The denoiser runs only where a surface may be glossy: the same balls as mirrors (every
/// roughness factor at 0.02, which no texture can raise) render the same image with it on
/// and off, and no frame times it.
#[test]
fn a_scene_of_mirrors_runs_no_denoiser() {
    let mut scene = srrt::scene::load("glossy").unwrap();
    for m in scene.materials.iter_mut().filter(|m| m.fresnel) {
        m.roughness = 0.02;
    }
    let view = scene.view(None).unwrap().clone();
    let camera = Camera::new(&view, SIZE.0, SIZE.1, scene.bounds());
    let gpu = common::gpu();
    let image = |denoise: bool| {
        let settings = RenderSettings {
            denoise,
            ..RenderSettings::new(SIZE.0, SIZE.1)
        };
        let mut r = Renderer::with_settings(&gpu, &scene, settings).unwrap();
        let stats = r.render(&camera, &view.name, Scenario::Bvh).unwrap();
        assert_eq!(stats.glossy_pixels, 0);
        assert!(
            stats.timings_ms.get("denoise").is_none(),
            "denoise {denoise}: {:?}",
            stats.timings_ms
        );
        rgb(&r)
    };
    assert!(image(true) == image(false), "the denoiser changed a scene of mirrors");
}

/// What the denoiser's textures hold where this frame has no glossy pixel, and the trace's
/// where it traced nothing, are never read: two sequences end in the same two frames (camera
/// B with no pixel traced, a coverage region of no rows, then B), one after frames of the
/// balls (their glossy pixels fill the textures of the ping-pong's frames), the other after
/// as many empty frames (nothing written). B comes out byte-identical:
/// - the balls seen a little from the side (A), two frames: they leave guides and
///   accumulations beside B's glossy pixels, which B's spatial taps skip (another frame's
///   stamp), and which its temporal pass skips too (not the previous frame's, although the
///   floor lies at the same distance there);
/// - seen from B, with only every other row traced in B: they leave reflections in the rows
///   between (the compaction marks them untraced) and denoised ones (the shade pass reads
///   them only where this frame traced);
/// - A's one frame, whose stamp the last B frame takes again (the stamps came round): the
///   denoiser's textures were renewed.
#[test]
fn the_denoiser_reads_nothing_an_earlier_frame_left() {
    let scene = srrt::scene::load("glossy").unwrap();
    let view = scene.view(None).unwrap().clone();
    let b = Camera::new(&view, SIZE.0, SIZE.1, scene.bounds());
    let forward = view.target - view.eye;
    let aside = forward.cross(view.up).normalize() * 0.03 * forward.length();
    let mut moved = view.clone();
    moved.eye += aside;
    moved.target += aside;
    let a = Camera::new(&moved, SIZE.0, SIZE.1, scene.bounds());
    let gpu = common::gpu();
    let last = |first: Option<&Camera>, frames: usize, wrap: bool, rows: Option<(u32, u32)>| {
        let mut r = Renderer::with_settings(&gpu, &scene, RenderSettings::new(SIZE.0, SIZE.1)).unwrap();
        let frame = |r: &mut Renderer, camera: &Camera, rows| {
            r.set_coverage_region(rows);
            r.render(camera, &view.name, Scenario::Bvh).unwrap().trace.glossy_rays
        };
        for _ in 0..frames {
            match first {
                Some(camera) => assert!(frame(&mut r, camera, None) > 5000),
                None => assert_eq!(frame(&mut r, &b, Some((0, 1))), 0),
            }
        }
        if wrap {
            r.skip_to_last_denoise_stamp();
        }
        assert_eq!(frame(&mut r, &b, Some((0, 1))), 0);
        assert!(frame(&mut r, &b, rows) > 2000);
        rgb(&r)
    };
    for (first, frames, wrap, rows) in [(&a, 2, false, None), (&b, 2, false, Some((1, 2))), (&a, 1, true, None)] {
        let after_balls = last(Some(first), frames, wrap, rows);
        let after_nothing = last(None, frames, wrap, rows);
        let differ = after_balls
            .pixels()
            .zip(after_nothing.pixels())
            .filter(|(p, q)| p != q)
            .count();
        assert_eq!(
            differ, 0,
            "B's last frame (rows {rows:?}, stamps come round {wrap}) differs at {differ} pixels after the \
             balls' frames"
        );
    }
}
