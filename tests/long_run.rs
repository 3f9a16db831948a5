//! Long runs stay flat: after the warm-up, frames add no memory. On lavapipe the growth was
//! llvmpipe's JIT code, a shader recompiled on every dispatch because a loop bound came from a
//! uniform buffer (issue 16): counted here as new mappings of the process, which it showed as
//! two to four a frame (the shade pass's lights loop, the trace's bounces and grid loops).

mod common;
use srrt::{Camera, Renderer, Scenario};

/// The process's memory mappings and resident kilobytes (Linux).
fn memory() -> Option<(usize, u64)> {
    let maps = std::fs::read_to_string("/proc/self/maps").ok()?.lines().count();
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let rss = status
        .lines()
        .find(|l| l.starts_with("VmRSS"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()?;
    Some((maps, rss))
}

#[test]
fn frames_after_the_warm_up_add_no_memory() {
    if memory().is_none() {
        return common::skip("no /proc on this system");
    }
    let gpu = common::gpu();
    let scene = srrt::scene::load("sphere").unwrap();
    let (w, h) = (64, 36);
    let mut r = Renderer::new(&gpu, &scene, w, h).unwrap();
    let view = scene.view(None).unwrap();
    let camera = Camera::new(view, w, h, scene.bounds());
    for scenario in [Scenario::None, Scenario::Selective, Scenario::Bvh] {
        // The warm-up: pools, caches and the allocator settle.
        for _ in 0..40 {
            r.render(&camera, &view.name, scenario).unwrap();
            let _ = r.read_output().unwrap();
        }
        // Two windows of 60 frames: a leak grows in both (the JIT leak: two to four mappings a
        // frame), a one-off (the allocator or llvmpipe mapping a new arena once, seen as 2
        // mappings and 24–31 MB in one window of a loaded machine) in one of them only.
        let growth = [
            window(&mut r, &camera, &view.name, scenario),
            window(&mut r, &camera, &view.name, scenario),
        ];
        let (maps, grown_mb) = growth
            .into_iter()
            .min_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)))
            .unwrap();
        eprintln!("{scenario}: 60 frames, twice: {growth:?} (new mappings, MB resident)");
        assert!(
            maps <= 4,
            "{scenario}: {maps} new mappings in 60 frames, in both windows"
        );
        assert!(
            grown_mb < 16.0,
            "{scenario}: resident memory grew {grown_mb:.1} MB in 60 frames, in both windows"
        );
    }
}

/// New mappings and resident MB over 60 frames.
fn window(r: &mut Renderer, camera: &Camera, view: &str, scenario: Scenario) -> (i64, f64) {
    let (maps, rss) = memory().unwrap();
    for _ in 0..60 {
        r.render(camera, view, scenario).unwrap();
        let _ = r.read_output().unwrap();
    }
    let (maps_after, rss_after) = memory().unwrap();
    (
        maps_after as i64 - maps as i64,
        rss_after.saturating_sub(rss) as f64 / 1024.0,
    )
}
