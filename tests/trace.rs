//! Reflections against exact expectations: an analytic mirror, a lone mirror, and the paper's
//! invariant that selective tracing changes nothing but the cost.

mod common;
use glam::{Vec3, Vec4};
use srrt::color::encode_srgb8;
use srrt::render::shading::shade_surface;
use srrt::scene::Scene;
use srrt::{Camera, RenderSettings, Renderer, Scenario};
use std::path::Path;

struct Frame {
    image: image::RgbaImage,
    gbuffer: srrt::GBufferReadback,
    stats: srrt::FrameStats,
    camera: Camera,
}

fn render(gpu: &srrt::Gpu, scene: &Scene, scenario: Scenario, size: (u32, u32), m: u32) -> Frame {
    render_bounces(gpu, scene, scenario, size, m, 1)
}

fn render_bounces(
    gpu: &srrt::Gpu,
    scene: &Scene,
    scenario: Scenario,
    (w, h): (u32, u32),
    m: u32,
    bounces: u32,
) -> Frame {
    let view = scene.view(None).unwrap();
    let camera = Camera::new(view, w, h, scene.bounds());
    let settings = RenderSettings {
        abuffer: m,
        bounces,
        ..RenderSettings::new(w, h)
    };
    let mut r = Renderer::with_settings(gpu, scene, settings).unwrap();
    let stats = r.render(&camera, &view.name, scenario).unwrap();
    Frame {
        image: r.read_output().unwrap(),
        gbuffer: r.read_gbuffer().unwrap(),
        stats,
        camera,
    }
}

/// The CPU's deferred colour of pixel `i` and its G-buffer surface (position, normal, r).
fn direct(scene: &Scene, f: &Frame, i: usize) -> (Vec3, Vec3, Vec3, f32) {
    let g = &f.gbuffer;
    let p = Vec3::from_slice(&g.position_id[i][..3]);
    let n = Vec3::from_slice(&g.normal_material[i][..3]);
    let [dr, dg, db, r] = g.diffuse_reflectivity[i];
    let m = &scene.materials[g.normal_material[i][3] as usize];
    (
        shade_surface(
            scene,
            p,
            n,
            (f.camera.eye - p).normalize(),
            Vec3::new(dr, dg, db),
            m,
            Vec4::from_slice(&g.reflectance[i]).truncate().extend(r),
            g.reflectance[i][3],
        ),
        p,
        n,
        r,
    )
}

fn close(got: &image::Rgba<u8>, want: [u8; 3], tolerance: i32) -> bool {
    (0..3).all(|c| (got.0[c] as i32 - want[c] as i32).abs() <= tolerance)
}

#[test]
fn mirror_floor_reflects_the_quad_exactly() {
    check_mirror(&common::mirror(), 1);
}

/// With two bounces a reflective quad shows, in the floor, its own reflection (of the sky).
#[test]
fn second_bounce_reflects_the_reflection() {
    let scene = common::mirror().replace("[material.red]\n", "[material.red]\nreflectivity = 0.5\n");
    check_mirror(&scene, 2);
}

fn check_mirror(toml: &str, bounces: u32) {
    let gpu = common::gpu();
    let scene = common::scene_from_toml(toml, Path::new("."));
    let m = 512;
    let f = render_bounces(&gpu, &scene, Scenario::Selective, (160, 120), m, bounces);
    let texel = scene.bounds().enclosing_cube().size / m as f32;
    let red = &scene.materials[scene.material_index("red").unwrap()];
    let (mut hits, mut misses) = (0, 0);
    for (i, px) in f.image.pixels().enumerate() {
        let (colour, p, n, r) = direct(&scene, &f, i); // only the floor: n = +y
        if r <= 0.0 || f.gbuffer.position_id[i][3] < 0.0 || n.y < 0.999 {
            continue;
        }
        let d = (p - f.camera.eye).normalize().reflect(n);
        // The red quad spans x ∈ [−1, 1], y ∈ [0.5, 2.5] in the plane z = −2.
        let t = (-2.0 - p.z) / d.z;
        let q = p + d * t;
        let margin = 3.0 * texel;
        let inside = t > 0.0 && q.x.abs() < 1.0 - margin && (q.y - 1.5).abs() < 1.0 - margin;
        let outside = t <= 0.0 || q.x.abs() > 1.0 + margin || (q.y - 1.5).abs() > 1.0 + margin;
        let reflection = if inside {
            // (A plain blend: no reflectance or roughness.)
            let c = shade_surface(&scene, q, Vec3::Z, -d, red.diffuse, red, Vec4::ZERO, 0.0);
            // A second bounce leaves the quad upwards and towards the eye: the sky.
            if bounces > 1 {
                (1.0 - red.reflectivity) * c + red.reflectivity * scene.background
            } else {
                c
            }
        } else if outside {
            scene.background
        } else {
            continue;
        };
        let want = encode_srgb8((1.0 - r) * colour + r * reflection);
        assert!(
            close(px, want, 2),
            "pixel {i} ({}): GPU {:?}, expected {want:?}",
            if inside { "hit" } else { "miss" },
            px.0
        );
        if inside { hits += 1 } else { misses += 1 }
    }
    assert!(hits > 500 && misses > 500, "{hits} hits, {misses} misses checked");
    assert_eq!(f.stats.traced_pixels, f.stats.reflective_pixels);
}

/// The mirror floor alone, under the sky: every reflection ray misses.
fn lone_mirror() -> Scene {
    let lone = [
        "background = [0.1, 0.2, 0.6]\n",
        common::snippet::MIRROR_FLOOR,
        &common::snippet::mirror_material(0.4, 0.6),
        common::snippet::LIGHT,
        &common::snippet::view("v", [0.0, 1.2, 4.0], [0.0, 0.0, -1.0], 50.0),
    ]
    .concat();
    common::scene_from_toml(&lone, Path::new("."))
}

#[test]
fn a_lone_mirror_reflects_only_the_background() {
    let gpu = common::gpu();
    let scene = lone_mirror();
    assert_eq!(scene.triangle_count(), 2, "only the mirror");
    let f = render(&gpu, &scene, Scenario::Selective, (96, 72), 256);
    let mut checked = 0;
    for (i, px) in f.image.pixels().enumerate() {
        let (colour, _, _, r) = direct(&scene, &f, i);
        if r > 0.0 && f.gbuffer.position_id[i][3] >= 0.0 {
            let want = encode_srgb8((1.0 - r) * colour + r * scene.background);
            assert!(close(px, want, 1), "pixel {i}: GPU {:?}, expected {want:?}", px.0);
            checked += 1;
        }
    }
    assert!(checked > 2000);
}

/// Selective equals full on reflective pixels, both equal `none` elsewhere, and each traces
/// what it should.
fn check_invariants(name: &str) {
    let gpu = common::gpu();
    let scene = srrt::scene::load(name).unwrap();
    let size = (240, 135);
    let none = render(&gpu, &scene, Scenario::None, size, 512);
    let full = render(&gpu, &scene, Scenario::Full, size, 512);
    let selective = render(&gpu, &scene, Scenario::Selective, size, 512);
    let covered = none.gbuffer.position_id.iter().filter(|p| p[3] >= 0.0).count() as u64;
    assert_eq!(
        selective.stats.traced_pixels, selective.stats.reflective_pixels,
        "{name}"
    );
    assert_eq!(
        full.stats.traced_pixels, covered,
        "{name}: full traces every covered pixel"
    );
    let (mut reflective, mut differ, mut changed) = (0, 0, 0);
    for (i, ((n, f), s)) in none
        .image
        .pixels()
        .zip(full.image.pixels())
        .zip(selective.image.pixels())
        .enumerate()
    {
        if none.gbuffer.diffuse_reflectivity[i][3] > 0.0 && none.gbuffer.position_id[i][3] >= 0.0 {
            reflective += 1;
            differ += !close(f, [s.0[0], s.0[1], s.0[2]], 2) as u32;
            let (colour, _, _, r) = direct(&scene, &selective, i);
            changed += !close(s, encode_srgb8((1.0 - r) * colour + r * scene.background), 2) as u32;
        } else {
            assert_eq!(f, n, "{name}: pixel {i} is not reflective: full must equal none");
            assert_eq!(s, n, "{name}: pixel {i} is not reflective: selective must equal none");
        }
    }
    assert_eq!(reflective as u64, selective.stats.reflective_pixels);
    assert!(
        differ * 1000 <= reflective,
        "{name}: {differ} of {reflective} reflective pixels differ"
    );
    // The reflections are really there: most mirror pixels reflect something, not the sky.
    assert!(
        changed * 2 > reflective,
        "{name}: only {changed} of {reflective} pixels reflect geometry"
    );
}

#[test]
fn selective_equals_full_sphere() {
    check_invariants("sphere");
}

#[test]
fn selective_equals_full_teapot() {
    check_invariants("teapot");
}

/// The screen-coverage experiment's region traces exactly the covered pixels of its rows
/// (k of every 32), whatever their reflectivity.
#[test]
fn coverage_region_traces_the_covered_pixels_of_its_rows() {
    let gpu = common::gpu();
    let scene = srrt::scene::load("sphere").unwrap();
    let (w, h) = (160, 90);
    let view = scene.view(None).unwrap();
    let camera = Camera::new(view, w, h, scene.bounds());
    let settings = RenderSettings {
        abuffer: 256,
        ..RenderSettings::new(w, h)
    };
    let mut r = Renderer::with_settings(&gpu, &scene, settings).unwrap();
    let g = {
        r.render(&camera, &view.name, Scenario::None).unwrap();
        r.read_gbuffer().unwrap()
    };
    let mut traced = Vec::new();
    for k in [0u32, 5, 13, 32] {
        r.set_coverage_region(Some((k, 32)));
        let stats = r.render(&camera, &view.name, Scenario::Selective).unwrap();
        let want = (0..g.position_id.len())
            .filter(|&i| (i as u32 / w) % 32 < k && g.position_id[i][3] >= 0.0)
            .count() as u64;
        assert_eq!(stats.traced_pixels, want, "region {k}/32");
        traced.push(stats.traced_pixels);
    }
    assert_eq!(traced[0], 0, "an empty region traces nothing");
    let reflective = (0..g.position_id.len())
        .filter(|&i| g.position_id[i][3] >= 0.0 && g.diffuse_reflectivity[i][3] > 0.0)
        .count() as u64;
    assert!(traced[3] > reflective, "the whole screen is more than the mirror");
    r.set_coverage_region(None);
    let stats = r.render(&camera, &view.name, Scenario::Selective).unwrap();
    assert_eq!(stats.traced_pixels, reflective, "None restores selective");
}

/// The trace in chunks (each its own submission, for a GPU's watchdog) traces what one
/// submission traces: the same image and the same work, every listed ray once — with chunks that
/// are not a multiple of the workgroup (the last group of a chunk stops at its end) and with
/// chunks past the list's end (they dispatch nothing).
#[test]
fn a_trace_in_chunks_traces_what_one_submission_traces() {
    let scene = srrt::scene::load("teapot").unwrap();
    let gpu = common::gpu();
    let (w, h) = (160, 90);
    let view = scene.view(None).unwrap();
    let camera = Camera::new(view, w, h, scene.bounds());
    for scenario in [Scenario::Full, Scenario::Selective, Scenario::Bvh] {
        let mut frames = Vec::new();
        for chunk in [srrt::render::trace::TRACE_CHUNK_RAYS, 1000] {
            let settings = RenderSettings {
                abuffer: 256,
                bounces: 2,
                trace_chunk: chunk,
                ..RenderSettings::new(w, h)
            };
            let mut r = Renderer::with_settings(&gpu, &scene, settings).unwrap();
            let stats = r.render(&camera, &view.name, scenario).unwrap();
            frames.push((r.read_output().unwrap(), stats));
        }
        let (one, chunked) = (&frames[0], &frames[1]);
        assert_eq!(one.1.trace.submissions, 1, "{scenario}");
        assert_eq!(chunked.1.trace.submissions, (w * h).div_ceil(1000) as u64, "{scenario}");
        assert!(
            chunked.1.traced_pixels > 1000,
            "{scenario}: more than one chunk holds rays"
        );
        assert_eq!(one.1.traced_pixels, chunked.1.traced_pixels, "{scenario}");
        let work = |s: &srrt::FrameStats| srrt::render::trace::TraceStats {
            submissions: 0,
            ..s.trace.clone()
        };
        assert_eq!(work(&one.1), work(&chunked.1), "{scenario}: every ray traced once");
        assert!(one.0 == chunked.0, "{scenario}: the chunked trace gives the same image");
    }
}

/// Every pass a frame times is one of `stats::Pass` (the names Table 2 groups), in every
/// scenario and both layouts, and Table 2's groups add up to the timed passes but the census.
#[test]
fn every_timed_pass_is_a_known_pass() {
    use srrt::render::Refresh;
    use srrt::render::frame::stats::Pass;
    use srrt::render::representation::abuffer::AbufferLayout;
    let gpu = common::gpu();
    for scene_name in ["sphere", "sphere-animated"] {
        let scene = srrt::scene::load(scene_name).unwrap();
        let view = scene.view(None).unwrap();
        let camera = Camera::new(view, 64, 36, scene.bounds());
        for layout in [AbufferLayout::Packed, AbufferLayout::Paged] {
            let settings = RenderSettings {
                abuffer: 128,
                layout,
                refresh: Refresh::All,
                ..RenderSettings::new(64, 36)
            };
            let mut r = Renderer::with_settings(&gpu, &scene, settings).unwrap();
            for scenario in [Scenario::None, Scenario::Full, Scenario::Selective, Scenario::Bvh] {
                let stats = r.render(&camera, &view.name, scenario).unwrap();
                let mut grouped = 0.0;
                for (name, ms) in &stats.timings_ms.passes {
                    let pass = Pass::from_name(name).unwrap_or_else(|| panic!("{scenario}: unknown pass {name}"));
                    if pass.group().is_some() {
                        grouped += ms;
                    }
                }
                let t = &stats.table2_ms;
                assert!((t.total - grouped).abs() < 1e-9, "{scene_name} {layout} {scenario}");
                assert!(
                    t.ray_tracing > 0.0 || !scenario.traces(),
                    "{scenario}: the trace is timed"
                );
            }
        }
    }
}

/// `trace.voxels_visited` counts every step of the 3D-DDA, filled voxel or not, and an empty
/// brick of the occupancy level is one step: over a lone mirror every reflection ray misses and
/// walks from its voxel to the side of the box, and the CPU walks the same voxels ray by ray,
/// counting one step for each voxel in a brick that holds something and one for each empty
/// brick crossed. Both layouts walk the same voxels and texels and find the same texels empty
/// (`trace.empty_texels`, never more than the texels visited; the floor's border voxels hold
/// some).
#[test]
fn the_trace_counts_every_voxel_it_steps_through() {
    use srrt::render::representation::abuffer::AbufferLayout;
    let gpu = common::gpu();
    let scene = lone_mirror();
    let (w, h) = (96, 72);
    let camera = Camera::new(scene.view(None).unwrap(), w, h, scene.bounds());
    let mut work = Vec::new();
    for layout in [AbufferLayout::Packed, AbufferLayout::Paged] {
        let settings = RenderSettings {
            abuffer: 256,
            layout,
            ..RenderSettings::new(w, h)
        };
        let mut renderer = srrt::Renderer::with_settings(&gpu, &scene, settings).unwrap();
        let stats = renderer.render(&camera, "v", Scenario::Selective).unwrap();
        let rays = renderer.reflection_rays().unwrap();
        assert_eq!(rays.len() as u64, stats.traced_pixels);
        assert!(rays.len() > 1000, "{} rays", rays.len());
        let bricks = renderer
            .last_representation()
            .unwrap()
            .voxels
            .read_bricks(&gpu)
            .unwrap();
        // The voxel grid in world units; every ray starts just above the floor, inside it.
        let (b, n) = (renderer.scene_box(), stats.voxels.resolution);
        let cell = b.size as f64 / n as f64;
        const BRICK: u32 = srrt::render::representation::grid::BRICK as u32;
        let per_side = n.div_ceil(BRICK);
        let brick_of = |c: [i64; 3]| {
            let k = c.map(|x| x as u32 / BRICK);
            ((k[2] * per_side + k[1]) * per_side + k[0]) as usize
        };
        let (mut expected, mut voxels) = (0u64, 0u64);
        for ray in &rays {
            let o = (ray.origin - b.min).as_dvec3() / cell;
            let d = ray.direction.as_dvec3();
            let mut c = [0, 1, 2].map(|a| (o[a].floor() as i64).clamp(0, n as i64 - 1));
            let step = [0, 1, 2].map(|a| if d[a] >= 0.0 { 1 } else { -1 });
            let t_delta = [0, 1, 2].map(|a| (1.0 / d[a]).abs());
            let mut t_next = [0, 1, 2].map(|a| ((c[a] + (step[a] > 0) as i64) as f64 - o[a]) / d[a]);
            let mut last_brick = None;
            while c.iter().all(|&x| (0..n as i64).contains(&x)) {
                voxels += 1;
                let brick = brick_of(c);
                let empty = bricks[brick] & 1 == 0;
                if !empty || last_brick != Some(brick) {
                    expected += 1;
                }
                last_brick = Some(brick);
                let a = (0..3).min_by(|&x, &y| t_next[x].total_cmp(&t_next[y])).unwrap();
                c[a] += step[a];
                t_next[a] += t_delta[a];
            }
        }
        assert!(
            expected < voxels / 2,
            "the empty bricks save most steps: {expected} of {voxels}"
        );
        let t = &stats.trace;
        assert_eq!(
            t.voxels_visited, expected,
            "{layout}: voxels visited, and crossed by the rays"
        );
        assert!(t.empty_texels <= t.texels_visited && t.texels_visited > 0, "{t:?}");
        work.push((t.voxels_visited, t.texels_visited, t.empty_texels));
    }
    assert_eq!(work[0], work[1], "packed and paged walk the same voxels and texels");
    // The quad's border leaves texels of its voxels without an entry.
    assert!(work[0].2 > 0, "some texels searched are empty: {work:?}");
}
