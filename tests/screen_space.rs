//! The screen-space stage (`--screen-space on`): its depth pyramid against the CPU's, and the
//! frames it makes against the world-space trace's and the exact reference's.

mod common;
use srrt::scene::Scene;
use srrt::{Camera, FrameStats, RenderSettings, Renderer, Scenario};
use std::path::Path;

fn render<'g>(
    gpu: &'g srrt::Gpu,
    scene: &Scene,
    scenario: Scenario,
    (w, h): (u32, u32),
    on: bool,
) -> (Renderer<'g>, FrameStats) {
    let view = scene.view(None).unwrap();
    let camera = Camera::new(view, w, h, scene.bounds());
    let settings = RenderSettings {
        abuffer: 512,
        screen_space: on,
        ..RenderSettings::new(w, h)
    };
    let mut r = Renderer::with_settings(gpu, scene, settings).unwrap();
    let stats = r.render(&camera, &view.name, scenario).unwrap();
    (r, stats)
}

/// Level 0 holds the depth buffer (here against the CPU's projection of the G-buffer's
/// positions) and, as its nearest, the depth of a neighbour that stands out nearer by a step
/// (computed here from level 0's depths); every level above holds the nearest (greatest:
/// reversed depth) and farthest of the texels below it, the last column and row of an odd level
/// below included: 150×90 halves to 75×45, 37×22, 18×11, … (odd sizes at three levels).
#[test]
fn the_depth_pyramid_holds_each_cells_nearest_and_farthest() {
    let gpu = common::gpu();
    let scene = srrt::scene::load("teapot").unwrap();
    let (w, h) = (150, 90);
    let (r, stats) = render(&gpu, &scene, Scenario::Bvh, (w, h), true);
    let levels = r.read_depth_pyramid().unwrap();
    assert_eq!(levels.len(), 8, "150 → 75 → 37 → 18 → 9 → 4 → 2 → 1");
    let texels: usize = levels.iter().map(|l| l.depths.len()).sum();
    assert_eq!(stats.depth_pyramid_bytes, 8 * texels as u64, "two floats a texel");
    let g = r.read_gbuffer().unwrap();
    let view_proj = Camera::new(scene.view(None).unwrap(), w, h, scene.bounds()).view_proj();
    let level0 = &levels[0];
    assert_eq!(level0.size, (w, h));
    let depth_at = |x: i64, y: i64| {
        let inside = x >= 0 && y >= 0 && x < w as i64 && y < h as i64;
        if inside {
            level0.depths[(y * w as i64 + x) as usize][1]
        } else {
            0.0
        }
    };
    let mut edges = 0;
    for (i, p) in g.position_id.iter().enumerate() {
        let (x, y) = ((i as u32 % w) as i64, (i as u32 / w) as i64);
        // The rasterizer's depth, the CPU's projection beside it (0: no surface).
        let c = view_proj * glam::Vec4::new(p[0], p[1], p[2], 1.0);
        let expected = if p[3] < 0.0 { 0.0 } else { c.z / c.w };
        assert!(expected > 0.0, "the teapot's room fills the view");
        let [nearest, z] = level0.depths[i];
        assert!(
            (z - expected).abs() <= 1e-4 * expected,
            "level 0 pixel ({x}, {y}): depth {z}, expected {expected}"
        );
        // The nearer edge: a neighbour nearer by a step, not by the slope the opposite one shows.
        let mut edge = 0.0f32;
        for (dx, dy) in [(1, 0), (0, 1)] {
            let (before, after) = (depth_at(x - dx, y - dy), depth_at(x + dx, y + dy));
            let slope_tolerance = 1e-5 * z;
            if before - z > 2.0 * (after - z).abs() + slope_tolerance {
                edge = edge.max(before);
            }
            if after - z > 2.0 * (before - z).abs() + slope_tolerance {
                edge = edge.max(after);
            }
        }
        edges += (edge > z) as u32;
        assert_eq!(nearest, z.max(edge), "level 0 pixel ({x}, {y}): nearest");
    }
    assert!(
        edges > 100,
        "the teapot's silhouette has nearer edges beside it: {edges} pixels"
    );
    for k in 1..levels.len() {
        let (below, level) = (&levels[k - 1], &levels[k]);
        let (bw, bh) = below.size;
        let (lw, lh) = level.size;
        assert_eq!((lw, lh), ((w >> k).max(1), (h >> k).max(1)));
        for y in 0..lh {
            for x in 0..lw {
                // 2×2 below, 3 wide (high) on the last column (row) over an odd size.
                let span = |c: u32, last: u32, size: u32| if c == last && size % 2 == 1 { 3 } else { 2 };
                let (mut near, mut far) = (0.0f32, 1.0f32);
                for dy in 0..span(y, lh - 1, bh) {
                    for dx in 0..span(x, lw - 1, bw) {
                        let (bx, by) = (2 * x + dx, 2 * y + dy);
                        if bx < bw && by < bh {
                            let d = below.depths[(by * bw + bx) as usize];
                            near = near.max(d[0]);
                            far = far.min(d[1]);
                        }
                    }
                }
                let got = level.depths[(y * lw + x) as usize];
                assert_eq!(got, [near, far], "level {k} texel ({x}, {y})");
            }
        }
    }
}

/// The share of pixels whose colour differs by more than 8 levels in a channel.
fn differing(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    let n = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| (0..3).any(|c| (p.0[c] as i32 - q.0[c] as i32).abs() > 8))
        .count();
    n as f64 / (a.width() * a.height()) as f64
}

/// The screen answers only where the camera saw the way: the frame is the world-space
/// trace's, up to the pixels' sampling (measured: 7 of 230,400 pixels on the teapot at
/// 640×360), and the counters say the screen took part.
fn check_same_as_world_space(scene: &Scene, scenario: Scenario) {
    let gpu = common::gpu();
    let size = (320, 180);
    let (off, off_stats) = render(&gpu, scene, scenario, size, false);
    let (on, on_stats) = render(&gpu, scene, scenario, size, true);
    let share = differing(&off.read_output().unwrap(), &on.read_output().unwrap());
    assert!(
        share <= 5e-4,
        "{} {scenario}: {:.4}% of the pixels differ",
        scene.name,
        100.0 * share
    );
    let t = &on_stats.trace;
    assert_eq!(on_stats.traced_pixels, off_stats.traced_pixels);
    assert!(
        t.screen_space_hits > 0 && t.screen_space_hits <= on_stats.traced_pixels,
        "{} of {} rays resolved on the screen",
        t.screen_space_hits,
        on_stats.traced_pixels
    );
    assert!(t.screen_space_steps >= t.screen_space_hits);
    assert_eq!(
        (off_stats.trace.screen_space_hits, off_stats.trace.screen_space_steps),
        (0, 0)
    );
    assert!(on_stats.timings_ms.get("depth_pyramid").is_some() && off_stats.timings_ms.get("depth_pyramid").is_none());
}

#[test]
fn screen_space_first_changes_nothing_but_the_cost_mirror() {
    let scene = common::scene_from_toml(&common::mirror(), Path::new("."));
    check_same_as_world_space(&scene, Scenario::Selective);
    check_same_as_world_space(&scene, Scenario::Bvh);
}

#[test]
fn screen_space_first_changes_nothing_but_the_cost_teapot() {
    let scene = srrt::scene::load("teapot").unwrap();
    check_same_as_world_space(&scene, Scenario::Selective);
    check_same_as_world_space(&scene, Scenario::Bvh);
    check_same_as_world_space(&scene, Scenario::Full);
}

/// A renderer made with the stage off has no pyramid; switched on after frames of `selective`
/// and `bvh` (their traces made without it), it makes the pyramid and frames exactly like those
/// of a renderer made with the stage on; switched off again, like its first.
#[test]
fn switching_the_stage_on_later_renders_as_starting_with_it() {
    let gpu = common::gpu();
    let scene = srrt::scene::load("teapot").unwrap();
    let size = (320, 180);
    let view = scene.view(None).unwrap();
    let camera = Camera::new(view, size.0, size.1, scene.bounds());
    let frame = |r: &mut Renderer, scenario| {
        let stats = r.render(&camera, &view.name, scenario).unwrap();
        (r.read_output().unwrap(), stats)
    };
    let (mut switched, _) = render(&gpu, &scene, Scenario::Bvh, size, false);
    let scenarios = [Scenario::Bvh, Scenario::Selective];
    let off = scenarios.map(|scenario| frame(&mut switched, scenario));
    assert!(off.iter().all(|(_, stats)| stats.depth_pyramid_bytes == 0));
    assert!(
        switched.read_depth_pyramid().is_err(),
        "no pyramid while the stage is off"
    );
    switched.set_screen_space(true);
    for scenario in scenarios {
        let (mut started_on, _) = render(&gpu, &scene, scenario, size, true);
        let (expected, expected_stats) = frame(&mut started_on, scenario);
        let (image, on) = frame(&mut switched, scenario);
        assert!(image == expected, "{scenario}: the switched renderer's frame");
        assert!(on.trace.screen_space_hits > 0, "{scenario}");
        assert_eq!(on.trace, expected_stats.trace, "{scenario}");
        assert_eq!(on.depth_pyramid_bytes, expected_stats.depth_pyramid_bytes);
        assert!(on.depth_pyramid_bytes > 0);
    }
    switched.set_screen_space(false);
    for (scenario, (off_image, off_stats)) in scenarios.into_iter().zip(&off) {
        let (image, again) = frame(&mut switched, scenario);
        assert!(&image == off_image, "{scenario}: switched off again");
        assert_eq!(&again.trace, &off_stats.trace, "{scenario}");
        assert!(again.depth_pyramid_bytes > 0, "the pyramid is kept");
    }
}

/// A scene made to fool a thickness guess: thin pillars a little in front of a wall, seen
/// reflected in a mirror floor (a screen march that took the wall behind them for a thick
/// surface would show wall where the pillars stand, or pillars where their gaps are).
fn pillars() -> Scene {
    let mut parts = vec![
        "background = [0.1, 0.2, 0.6]\n".to_string(),
        common::snippet::MIRROR_FLOOR.to_string(),
        common::snippet::mirror_material(0.3, 0.7),
        common::snippet::LIGHT.to_string(),
        common::snippet::view_v([0.0, 0.6, -1.0]),
        "[[object]]\nshape = \"quad\"\nmaterial = \"wall\"\nscale = [8.0, 1.0, 3.0]\nrotate = [90.0, 0.0, 0.0]\ntranslate = [0.0, 1.5, -3.0]\n"
            .to_string(),
        "[material.wall]\ndiffuse = [0.2, 0.5, 0.2]\n[material.pillar]\ndiffuse = [0.9, 0.8, 0.1]\n".to_string(),
    ];
    for k in 0..7 {
        let x = -1.5 + 0.5 * k as f32;
        parts.push(format!(
            "[[object]]\nshape = \"cube\"\nmaterial = \"pillar\"\nscale = [0.12, 2.0, 0.12]\ntranslate = [{x:?}, 1.0, -2.6]\n"
        ));
    }
    common::scene_from_toml(&parts.concat(), Path::new("."))
}

/// A red cube on a mirror floor that a board hovering before it hides from the camera, though
/// the floor shows it under the board: the screen saw nothing of it, so the rays that meet it
/// must go on in world space (the march passes behind the board's depths).
fn hidden_cube() -> Scene {
    let parts = [
        "background = [0.1, 0.2, 0.6]\n",
        common::snippet::MIRROR_FLOOR,
        &common::snippet::mirror_material(0.3, 0.7),
        common::snippet::LIGHT,
        &common::snippet::view_v([0.0, 0.3, -1.0]),
        "[[object]]\nname = \"cube\"\nshape = \"cube\"\nmaterial = \"red\"\nscale = [0.2, 0.2, 0.2]\ntranslate = [0.0, 0.1, 1.0]\n",
        "[[object]]\nshape = \"cube\"\nmaterial = \"board\"\nscale = [2.0, 0.5, 0.2]\ntranslate = [0.0, 0.65, 2.0]\n",
        "[material.red]\ndiffuse = [0.9, 0.1, 0.05]\n[material.board]\ndiffuse = [0.5, 0.5, 0.45]\n",
    ];
    common::scene_from_toml(&parts.concat(), Path::new("."))
}

/// The hidden cube is hidden (no pixel shows it) and seen in the mirror (the reference's
/// reflections are red there), and the stage's frame shows it as the reference does.
#[test]
fn a_cube_hidden_from_the_camera_is_seen_in_the_mirror() {
    let gpu = common::gpu();
    let scene = hidden_cube();
    let (w, h) = (320, 180);
    let red = scene.materials.iter().position(|m| m.diffuse.x > 0.8).unwrap() as f32;
    let (r, _) = render(&gpu, &scene, Scenario::Selective, (w, h), true);
    let g = r.read_gbuffer().unwrap();
    assert!(
        g.normal_material
            .iter()
            .zip(&g.position_id)
            .all(|(n, p)| p[3] < 0.0 || n[3] != red),
        "the board hides the cube"
    );
    let reference = common::reference(&scene, w, h);
    let image = image::DynamicImage::ImageRgba8(r.read_output().unwrap()).to_rgb8();
    let reddish = |img: &image::RgbImage| {
        img.pixels()
            .filter(|p| p.0[0] as i32 > p.0[1] as i32 + 40 && p.0[0] as i32 > p.0[2] as i32 + 40)
            .count()
    };
    let (want, got) = (reddish(&reference), reddish(&image));
    assert!(
        want > 20,
        "the reference shows the cube in the mirror ({want} red pixels)"
    );
    assert!(
        got.abs_diff(want) * 20 <= want,
        "{got} red pixels with the screen first, {want} in the reference"
    );
}

/// Against the exact reference the stage costs nothing: the perceptible pixels with it on stay
/// within 0.01 points of the world-space trace's (the target), on the pillars and the
/// teapot.
#[test]
fn screen_space_first_is_as_close_to_the_reference() {
    let gpu = common::gpu();
    let (w, h) = (320, 180);
    // (The hidden cube's scene has no ray the screen can answer: its mirror shows the sky, the
    // cube and the board's underside, none of which the camera sees.)
    for (scene, answers) in [
        (pillars(), true),
        (hidden_cube(), false),
        (srrt::scene::load("teapot").unwrap(), true),
    ] {
        let reference = common::reference(&scene, w, h);
        let perceptible = |on: bool| {
            let (r, stats) = render(&gpu, &scene, Scenario::Selective, (w, h), on);
            let image = image::DynamicImage::ImageRgba8(r.read_output().unwrap()).to_rgb8();
            let (c, _) = srrt::metrics::compare(&reference, &image, None).unwrap();
            (c.perceptible_percent / 100.0, stats)
        };
        let (off, _) = perceptible(false);
        let (on, stats) = perceptible(true);
        assert!(
            on <= off + 1e-4,
            "{}: {:.4}% perceptible with the screen first, {:.4}% without",
            scene.name,
            100.0 * on,
            100.0 * off
        );
        assert_eq!(
            stats.trace.screen_space_hits > 0,
            answers,
            "{}: whether the screen answers rays",
            scene.name
        );
    }
}

/// `render --debug screen-space` pictures which rays the screen answered: green where it found
/// the hit, orange where the world-space trace did.
#[test]
fn the_debug_picture_shows_where_the_screen_answered() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("teapot.png");
    let out_arg = out.to_str().unwrap();
    let size = ["--width", "160", "--height", "90", "--abuffer", "256"];
    let args = [
        &[
            "render",
            "--scene",
            "teapot",
            "--scenario",
            "bvh",
            "--screen-space",
            "on",
        ][..],
        &size,
        &["--debug", "screen-space", "--out", out_arg],
    ]
    .concat();
    let run = common::srrt(&args);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let picture = image::open(dir.path().join("teapot_screen_space.png"))
        .unwrap()
        .to_rgb8();
    let count = |c: [u8; 3]| picture.pixels().filter(|p| p.0 == c).count();
    let (screen, world) = (count([40, 200, 70]), count([230, 140, 30]));
    assert!(
        screen > 50 && world > 50,
        "{screen} pixels answered on the screen, {world} in world space"
    );
}
