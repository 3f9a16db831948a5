//! `report.md`: the run read like the paper's results section (§4), with the paper's own
//! figures beside ours and each target checked.

use super::paper::Paper;
use super::table::{fixed, markdown as table, opt};
use super::tables::Tables;
use super::{BenchResults, coverage_chart, peers_chart};
use std::fmt::Write;

/// The targets of the bench (ISSUES: `srrt bench`), checked against a run.
const SAVING_TARGET: f64 = 64.0;
const R2_TARGET: f64 = 0.97;
const INTERCEPT_TARGET: f64 = 5.0;

fn verdict(met: bool) -> &'static str {
    if met { "met" } else { "**not met**" }
}

/// The method beside the GPU BVH and Embree.
fn peers_section(md: &mut String, r: &BenchResults, t: &Tables) {
    let _ = writeln!(md, "## Peers: the method beside a GPU BVH and Embree\n");
    let _ = writeln!(
        md,
        "The same reflection rays through each: the representation (`selective`, `full`, in each \
         layout), a BVH built on the CPU (obvhs: PLOC, once for a static scene, every frame for a \
         moving one) and traversed on the same adapter (`bvh`), and Embree on the CPU's cores \
         (closest hits only, no alpha test, no shading: `srrt reference --reflection-rays`). \
         Construction = what the frame rebuilds (the representation every frame; a static \
         scene's BVH only once: its build is the build column); static rows are the median \
         frame, flythrough rows the mean over {} frames in motion. Ratios are over the first \
         row of each scene (`selective`, main layout). Per ray: the trace's work as its counters \
         (`trace.*`) count it — voxels the 3D-DDA stepped through, texels searched and those of \
         them that held nothing, entries loaded, exact triangle tests, BVH nodes; with the \
         screen-space stage on, the % of rays the screen answered (`trace.screen_space_hits`), \
         and MB counts its depth pyramid too. \
         The last two rows of a static view switch the stage the other way from the run's \
         `--screen-space`.\n",
        r.settings.flythrough_frames
    );
    table(
        md,
        &t.peers,
        &[
            ("scene", |r| r.scene.clone()),
            ("motion", |r| r.motion.to_string()),
            ("peer", |r| r.peer.clone()),
            ("device", |r| r.device.clone()),
            ("construction (ms)", |r| fixed(r.construction_ms, 1)),
            ("trace (ms)", |r| fixed(r.trace_ms, 1)),
            ("total (ms)", |r| opt(r.total_ms, 1)),
            ("rays", |r| r.rays.to_string()),
            ("Mrays/s", |r| fixed(r.mrays_per_s, 3)),
            ("MB", |r| opt(r.memory_mb, 2)),
            ("build (ms)", |r| opt(r.build_ms, 1)),
            ("construction ×", |r| fixed(r.construction_over_selective, 3)),
            ("trace ×", |r| fixed(r.trace_over_selective, 3)),
            ("total ×", |r| opt(r.total_over_selective, 3)),
            ("memory ×", |r| opt(r.memory_over_selective, 3)),
            ("voxels / ray", |r| opt(r.voxels_per_ray, 1)),
            ("texels / ray", |r| opt(r.texels_per_ray, 1)),
            ("empty texels / ray", |r| opt(r.empty_texels_per_ray, 1)),
            ("entries / ray", |r| opt(r.entries_per_ray, 1)),
            ("tests / ray", |r| opt(r.exact_tests_per_ray, 1)),
            ("nodes / ray", |r| opt(r.nodes_per_ray, 1)),
            ("answered on the screen", |r| {
                opt(r.screen_space_share.map(|s| 100.0 * s), 1)
            }),
        ],
    );
    let _ = writeln!(md);
    for peers in r.scenes.iter().map(|s| &s.peers).chain(&r.flythrough) {
        let _ = writeln!(
            md,
            "![{} peers]({}.png)\n",
            peers.scene,
            peers_chart(&peers.scene).display()
        );
    }
}

pub fn markdown(r: &BenchResults, t: &Tables, paper: &Paper) -> String {
    let s = &r.settings;
    let m = &r.machine;
    let mut md = String::new();
    let _ = writeln!(md, "# srrt bench: the paper's experiments (§4)\n");
    let _ = writeln!(
        md,
        "Frid Kastrati & Goswami, *Selective rasterized ray-traced reflections on the GPU*, STAG \
         2016, measured again by `srrt bench`. The paper's figures (an Intel Xeon E5-1650 with an \
         NVIDIA Quadro K4000, OpenGL 4.3) stand beside ours; compare ratios, not milliseconds, \
         unless both ran on a GPU.\n"
    );
    let _ = writeln!(md, "- command: `{}`", r.command);
    let _ = writeln!(
        md,
        "- machine: {} ({} cores), {:.0} GiB, {}",
        m.cpu, m.cores, m.memory_gib, m.os
    );
    let _ = writeln!(md, "- adapter: {} ({}), driver {}", m.adapter, m.adapter_type, m.driver);
    let _ = writeln!(
        md,
        "- settings (preset `{}`): {}×{}, A-buffers {}², voxels {}, one bounce, default views, \
         static camera, {} warm-up frame(s) (they grow the pools), median of {} frame(s); \
         coverage in steps of 1/{} of the screen; screen space first: {}",
        s.preset,
        s.width,
        s.height,
        s.abuffer,
        s.voxels
            .map_or("per scene (64³ / 64³ / 256³)".to_string(), |n| format!("{n}³")),
        s.warmup,
        s.repeat,
        s.coverage_steps,
        if s.screen_space { "on" } else { "off" }
    );
    let source = r.scenes.first().map(|x| format!("{:?}", x.selective.timing_source));
    let _ = writeln!(
        md,
        "- timing: {} (on a CPU adapter each pass is its own submission timed by the wall clock: \
         lavapipe's timestamps after rasterizing passes are wrong)",
        source.unwrap_or_else(|| "–".into())
    );
    let _ = writeln!(md, "- run time: {:.1} min", r.seconds / 60.0);
    for (scene, why) in &r.skipped {
        let _ = writeln!(md, "- **skipped** scene `{scene}`: {why}");
    }
    let _ = writeln!(md);

    // Table 1.
    let _ = writeln!(md, "## Table 1: A-buffer memory\n");
    let _ = writeln!(
        md,
        "Both modes rasterize every triangle once, along its dominant axis (the paper's \
         \"voxel-like end result\"); Hu et al. = scenario `full` stores each fragment in all \
         three A-buffers, ours = `selective` only in its voxel's dominant one. Memory = pages \
         taken × 4 entries × 32 bytes over the three axes, as the paper counts it (paging \
         included); used = entries × 32 bytes (what it would be without paging).\n"
    );
    table(
        &mut md,
        &t.table1,
        &[
            ("scene", |r| r.scene.clone()),
            ("voxels", |r| format!("{}³", r.voxels)),
            ("Hu et al. (MB)", |r| fixed(r.all_axes_mb, 2)),
            ("ours (MB)", |r| fixed(r.dominant_mb, 2)),
            ("saving", |r| format!("{:.1}%", r.saving_percent)),
            ("paper: Hu / ours (MB)", |r| {
                format!("{} / {}", opt(r.paper_hu_mb, 2), opt(r.paper_ours_mb, 2))
            }),
            ("paper gain", |r| format!("{}%", opt(r.paper_gain_percent, 2))),
            ("used: Hu / ours (MB)", |r| {
                format!("{:.2} / {:.2}", r.all_axes_used_mb, r.dominant_used_mb)
            }),
            ("used saving", |r| format!("{:.1}%", r.used_saving_percent)),
            ("Hu: lost to races (MB)", |r| fixed(r.all_axes_lost_mb, 2)),
            ("entries Hu / ours", |r| {
                format!("{} / {}", r.all_axes_entries, r.dominant_entries)
            }),
        ],
    );
    let met = t.table1.iter().all(|row| row.saving_percent >= SAVING_TARGET);
    let _ = writeln!(
        md,
        "\nTarget: saving ≥ {SAVING_TARGET}% on every scene (memory with paging, as the paper) — {}. \
         Entries are exactly a third in our mode; the pages are not: ours holds 1–2 entries in \
         most pages on the small scenes (the paper's Figure 5 sees the same), while Hu's lists, \
         where a surface seen edge-on leaves a row of its fragments in one texel, fill theirs.\n",
        verdict(met)
    );

    let _ = writeln!(
        md,
        "The packed layout (ours, `--layout packed`, the renderer's default) stores the same \
         fragments contiguously per texel, each as 8 bytes (depth and triangle: what the trace \
         reads), plus 4 bytes per texel (its offset) and 4 per texel of two or more entries (the \
         sort queue), nothing lost to races or paging.\n"
    );
    table(
        &mut md,
        &t.table1,
        &[
            ("scene", |r| r.scene.clone()),
            ("packed: Hu / ours (MB)", |r| {
                format!("{:.2} / {:.2}", r.packed_all_axes_mb, r.packed_dominant_mb)
            }),
            ("packed saving", |r| format!("{:.1}%", r.packed_saving_percent)),
        ],
    );

    // The layouts side by side.
    let _ = writeln!(md, "\n## A-buffer layouts: paged (the paper) and packed (ours)\n");
    let _ = writeln!(
        md,
        "The same frames in both layouts. Per ray: entries loaded (for packed, the binary \
         search's probes included), entries in the ray's depth window, exact triangle tests, \
         texels visited. Speed-up: paged ray-tracing ms over this layout's; construction: this \
         layout's construction ms over paged's.\n"
    );
    table(
        &mut md,
        &t.layouts,
        &[
            ("scene", |r| r.scene.clone()),
            ("scenario", |r| r.scenario.clone()),
            ("layout", |r| r.layout.clone()),
            ("construction (ms)", |r| fixed(r.construction_ms, 1)),
            ("ray tracing (ms)", |r| fixed(r.ray_tracing_ms, 1)),
            ("total (ms)", |r| fixed(r.total_ms, 1)),
            ("MB", |r| fixed(r.allocated_mb, 2)),
            ("loaded / ray", |r| fixed(r.loaded_per_ray, 1)),
            ("in window / ray", |r| fixed(r.in_window_per_ray, 2)),
            ("tests / ray", |r| fixed(r.exact_tests_per_ray, 2)),
            ("texels / ray", |r| fixed(r.texels_per_ray, 1)),
            ("trace speed-up", |r| format!("{:.2}×", r.ray_tracing_speedup)),
            ("construction ratio", |r| fixed(r.construction_ratio, 2)),
        ],
    );
    let _ = writeln!(md);

    peers_section(&mut md, r, t);

    // Figure 5.
    let _ = writeln!(md, "## Figure 5: used and wasted memory per axis\n");
    let _ = writeln!(md, "![Figure 5](figure5.png)\n");
    table(
        &mut md,
        &t.figure5,
        &[
            ("scene", |r| r.scene.clone()),
            ("mode", |r| r.mode.to_string()),
            ("axis", |r| r.axis.to_string()),
            ("entries", |r| r.entries.to_string()),
            ("used (MB)", |r| fixed(r.used_mb, 2)),
            ("waste (MB)", |r| fixed(r.waste_mb, 2)),
            ("allocated (MB)", |r| fixed(r.allocated_mb, 2)),
        ],
    );

    // Tables 2 and 3.
    let _ = writeln!(md, "\n## Table 2: milliseconds per stage\n");
    let _ = writeln!(
        md,
        "Construction = voxels + A-buffers, deferred = the G-buffer (the deferred geometry step), \
         ray tracing = the trace, others = the compaction of the pixels to trace and the deferred \
         shading. Reflective = the selective view's reflective pixels, % of the screen.\n"
    );
    table(
        &mut md,
        &t.table2,
        &[
            ("scene", |r| r.scene.clone()),
            ("scenario", |r| r.scenario.clone()),
            ("reflective", |r| format!("{:.1}%", r.reflective_percent)),
            ("traced pixels", |r| r.traced_pixels.to_string()),
            ("construction", |r| fixed(r.construction_ms, 2)),
            ("deferred", |r| fixed(r.deferred_ms, 2)),
            ("ray tracing", |r| fixed(r.ray_tracing_ms, 2)),
            ("others", |r| fixed(r.others_ms, 2)),
            ("total", |r| fixed(r.total_ms, 2)),
            ("paper total", |r| opt(r.paper_total_ms, 2)),
        ],
    );
    let _ = writeln!(
        md,
        "\n## Table 2, refresh columns: construction rebuilt every frame or only what moves\n"
    );
    let _ = writeln!(
        md,
        "`selective`, construction per frame (ms) with `--refresh all` (the paper, and the rows above) \
         and `--refresh moving` (the static meshes' part built once; a static view then builds nothing \
         after its first frame), medians of a static view or means over the flythrough.\n"
    );
    table(
        &mut md,
        &t.refresh,
        &[
            ("scene", |r| r.scene.clone()),
            ("motion", |r| r.motion.to_string()),
            ("frames", |r| r.frames.to_string()),
            ("construction, all", |r| fixed(r.construction_all_ms, 2)),
            ("construction, moving", |r| fixed(r.construction_moving_ms, 2)),
            ("moving / all", |r| format!("{:.1}%", 100.0 * r.construction_ratio)),
            ("total, all", |r| fixed(r.total_all_ms, 2)),
            ("total, moving", |r| fixed(r.total_moving_ms, 2)),
        ],
    );
    let _ = writeln!(md, "\n## Table 3: speed-ups\n");
    table(
        &mut md,
        &t.table3,
        &[
            ("scene", |r| r.scene.clone()),
            ("reflective", |r| format!("{:.1}%", r.reflective_percent)),
            ("selective/full", |r| format!("{:.2}×", r.selective_over_full)),
            ("paper", |r| format!("{}×", opt(r.paper_selective_over_full, 2))),
            ("selective/full, ray tracing", |r| {
                format!("{:.2}×", r.selective_over_full_ray_tracing)
            }),
            ("none/selective", |r| format!("{:.1}×", r.none_over_selective)),
            ("paper", |r| format!("{}×", opt(r.paper_none_over_selective, 2))),
            ("target", |r| {
                let met = r.paper_selective_over_full.map(|p| r.selective_over_full >= p);
                met.map_or("–", verdict).to_string()
            }),
        ],
    );
    let _ = writeln!(
        md,
        "\nTarget: selective/full at least the paper's, at the coverage stated. The paper does not \
         state its coverage; the speed-up falls as coverage grows (Figures 6–7).\n"
    );

    // Figures 6 and 7.
    let _ = writeln!(md, "## Figures 6–7: ray-tracing time against screen coverage\n");
    let _ = writeln!(
        md,
        "Every covered pixel of a growing region — k rows of every {0} (rows y with y mod {0} < k, \
         k = 0…{0}), interleaved so that each step samples the whole view rather than one band of \
         it — is traced as if reflective, through the dominant-axis A-buffers; the time is the \
         trace pass alone, as in the paper. The line is the least-squares fit over all steps.\n",
        s.coverage_steps
    );
    let (r2_met, intercept_met) = (format!("R² ≥ {R2_TARGET}"), format!("intercept < {INTERCEPT_TARGET}%"));
    table(
        &mut md,
        &t.coverage_fit,
        &[
            ("scene", |r| r.scene.clone()),
            ("slope (ms per %)", |r| fixed(r.slope_ms_per_percent, 3)),
            ("intercept (ms)", |r| fixed(r.intercept_ms, 2)),
            ("R²", |r| fixed(r.r2, 4)),
            ("whole screen (ms)", |r| fixed(r.full_screen_ms, 2)),
            ("intercept / whole screen", |r| {
                format!("{:.2}%", r.intercept_percent_of_full_screen)
            }),
            (&r2_met, |r| verdict(r.r2 >= R2_TARGET).to_string()),
            (&intercept_met, |r| {
                verdict(r.intercept_percent_of_full_screen.abs() < INTERCEPT_TARGET).to_string()
            }),
        ],
    );
    let _ = writeln!(md);
    for scene in &r.scenes {
        let chart = coverage_chart(&scene.scene);
        let _ = writeln!(md, "![{} coverage]({}.png)\n", scene.scene, chart.display());
    }
    let _ = writeln!(
        md,
        "The paper (Figures 6–7): linear for the sphere and the teapot; Sponza linear but for a \
         jump between 34.375% and 37.5%.\n"
    );

    // Figure 8.
    let _ = writeln!(md, "## Figure 8: {} against the exact reference\n", s.scenario);
    let _ = writeln!(
        md,
        "Reference: `srrt reference` (Embree on the CPU; same camera, pixel centres, shading and \
         textures, one bounce). Perceptible = Yee's metric (45°, γ 2.2, 100 cd/m²).\n"
    );
    table(
        &mut md,
        &t.figure8,
        &[
            ("scene", |r| r.scene.clone()),
            ("pixels", |r| r.pixels.to_string()),
            ("compared", |r| r.compared.to_string()),
            ("perceptible", |r| r.perceptible.to_string()),
            ("perceptible %", |r| format!("{:.3}%", r.perceptible_percent)),
            ("FLIP mean", |r| fixed(r.flip_mean, 4)),
            ("PSNR (dB)", |r| opt(r.psnr_db, 2)),
            ("paper", |r| {
                r.paper_perceptible_percent
                    .map_or("–".into(), |p| format!("{p}% (vs Maya)"))
            }),
        ],
    );
    let _ = writeln!(md);
    for scene in &r.scenes {
        let n = &scene.scene;
        let _ = writeln!(
            md,
            "- {n} (reference in {:.1} s): [selective](images/{n}_selective.png), \
             [bvh](images/{n}_bvh.png), \
             [reference](images/{n}_reference.png), [FLIP error](images/{n}_flip.png), \
             [perceptible pixels](images/{n}_perceptible.png), [reflective pixels](images/{n}_mask.png)",
            scene.reference_seconds
        );
    }
    let sponza_target = paper.figure8.sponza_perceptible_percent;
    if let Some(row) = t.figure8.iter().find(|x| x.scene == "sponza" && x.pixels == "all") {
        let _ = writeln!(
            md,
            "\nTarget: Sponza ≤ {sponza_target}% perceptible pixels — {}.",
            verdict(row.perceptible_percent <= sponza_target)
        );
    }
    let _ = writeln!(
        md,
        "\nEvery table is also in CSV and JSON beside this report (`table1`, `figure5`, `layouts`, \
         `peers`, `table2`, `table3`, `coverage`, `coverage_fit`, `figure8`), and `results.json` holds every frame's \
         full statistics."
    );
    md
}
