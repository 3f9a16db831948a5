//! `report.md`: the run read like the paper's results section (§4), with the paper's own
//! figures beside ours and each target checked.

use super::paper::Paper;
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

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map(|v| format!("{v:.digits$}")).unwrap_or_else(|| "–".into())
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
         row of each scene (`selective`, main layout).\n",
        r.settings.flythrough_frames
    );
    let _ = writeln!(
        md,
        "| scene | motion | peer | device | construction (ms) | trace (ms) | total (ms) | rays | Mrays/s | MB | build (ms) | construction × | trace × | total × | memory × |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for row in &t.peers {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.1} | {:.1} | {} | {} | {:.3} | {} | {} | {:.3} | {:.3} | {} | {} |",
            row.scene,
            row.motion,
            row.peer,
            row.device,
            row.construction_ms,
            row.trace_ms,
            opt(row.total_ms, 1),
            row.rays,
            row.mrays_per_s,
            opt(row.memory_mb, 2),
            opt(row.build_ms, 1),
            row.construction_over_selective,
            row.trace_over_selective,
            opt(row.total_over_selective, 3),
            opt(row.memory_over_selective, 3)
        );
    }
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
         coverage in steps of 1/{} of the screen",
        s.preset,
        s.width,
        s.height,
        s.abuffer,
        s.voxels
            .map_or("per scene (64³ / 64³ / 256³)".to_string(), |n| format!("{n}³")),
        s.warmup,
        s.repeat,
        s.coverage_steps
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
    let _ = writeln!(
        md,
        "| scene | voxels | Hu et al. (MB) | ours (MB) | saving | paper: Hu / ours (MB) | paper gain | used: Hu / ours (MB) | used saving | Hu: lost to races (MB) | entries Hu / ours |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    for row in &t.table1 {
        let _ = writeln!(
            md,
            "| {} | {}³ | {:.2} | {:.2} | {:.1}% | {} / {} | {}% | {:.2} / {:.2} | {:.1}% | {:.2} | {} / {} |",
            row.scene,
            row.voxels,
            row.all_axes_mb,
            row.dominant_mb,
            row.saving_percent,
            opt(row.paper_hu_mb, 2),
            opt(row.paper_ours_mb, 2),
            opt(row.paper_gain_percent, 2),
            row.all_axes_used_mb,
            row.dominant_used_mb,
            row.used_saving_percent,
            row.all_axes_lost_mb,
            row.all_axes_entries,
            row.dominant_entries
        );
    }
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
         entries contiguously per texel: entries × 32 bytes plus 8 bytes per texel (its offset and \
         a slot of the sort queue), \
         nothing lost to races or paging.\n"
    );
    let _ = writeln!(md, "| scene | packed: Hu / ours (MB) | packed saving |");
    let _ = writeln!(md, "|---|---|---|");
    for row in &t.table1 {
        let _ = writeln!(
            md,
            "| {} | {:.2} / {:.2} | {:.1}% |",
            row.scene, row.packed_all_axes_mb, row.packed_dominant_mb, row.packed_saving_percent
        );
    }

    // The layouts side by side.
    let _ = writeln!(md, "\n## A-buffer layouts: paged (the paper) and packed (ours)\n");
    let _ = writeln!(
        md,
        "The same frames in both layouts. Per ray: entries loaded (for packed, the binary \
         search's probes included), entries in the ray's depth window, exact triangle tests, \
         texels visited. Speed-up: paged ray-tracing ms over this layout's; construction: this \
         layout's construction ms over paged's.\n"
    );
    let _ = writeln!(
        md,
        "| scene | scenario | layout | construction (ms) | ray tracing (ms) | total (ms) | MB | loaded / ray | in window / ray | tests / ray | texels / ray | trace speed-up | construction ratio |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for row in &t.layouts {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.2} | {:.1} | {:.2} | {:.2} | {:.1} | {:.2}× | {:.2} |",
            row.scene,
            row.scenario,
            row.layout,
            row.construction_ms,
            row.ray_tracing_ms,
            row.total_ms,
            row.allocated_mb,
            row.loaded_per_ray,
            row.in_window_per_ray,
            row.exact_tests_per_ray,
            row.texels_per_ray,
            row.ray_tracing_speedup,
            row.construction_ratio
        );
    }
    let _ = writeln!(md);

    peers_section(&mut md, r, t);

    // Figure 5.
    let _ = writeln!(md, "## Figure 5: used and wasted memory per axis\n");
    let _ = writeln!(md, "![Figure 5](figure5.png)\n");
    let _ = writeln!(
        md,
        "| scene | mode | axis | entries | used (MB) | waste (MB) | allocated (MB) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    for row in &t.figure5 {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.2} | {:.2} | {:.2} |",
            row.scene, row.mode, row.axis, row.entries, row.used_mb, row.waste_mb, row.allocated_mb
        );
    }

    // Tables 2 and 3.
    let _ = writeln!(md, "\n## Table 2: milliseconds per stage\n");
    let _ = writeln!(
        md,
        "Construction = voxels + A-buffers, deferred = the G-buffer (the deferred geometry step), \
         ray tracing = the trace, others = the compaction of the pixels to trace and the deferred \
         shading. Reflective = the selective view's reflective pixels, % of the screen.\n"
    );
    let _ = writeln!(
        md,
        "| scene | scenario | reflective | traced pixels | construction | deferred | ray tracing | others | total | paper total |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    for row in &t.table2 {
        let _ = writeln!(
            md,
            "| {} | {} | {:.1}% | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {} |",
            row.scene,
            row.scenario,
            row.reflective_percent,
            row.traced_pixels,
            row.construction_ms,
            row.deferred_ms,
            row.ray_tracing_ms,
            row.others_ms,
            row.total_ms,
            opt(row.paper_total_ms, 2)
        );
    }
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
    let _ = writeln!(
        md,
        "| scene | motion | frames | construction, all | construction, moving | moving / all | total, all | total, moving |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    for row in &t.refresh {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.2} | {:.2} | {:.1}% | {:.2} | {:.2} |",
            row.scene,
            row.motion,
            row.frames,
            row.construction_all_ms,
            row.construction_moving_ms,
            100.0 * row.construction_ratio,
            row.total_all_ms,
            row.total_moving_ms
        );
    }
    let _ = writeln!(md, "\n## Table 3: speed-ups\n");
    let _ = writeln!(
        md,
        "| scene | reflective | selective/full | paper | selective/full, ray tracing | none/selective | paper | target |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    for row in &t.table3 {
        let target = row
            .paper_selective_over_full
            .map_or("–", |p| verdict(row.selective_over_full >= p));
        let _ = writeln!(
            md,
            "| {} | {:.1}% | {:.2}× | {}× | {:.2}× | {:.1}× | {}× | {} |",
            row.scene,
            row.reflective_percent,
            row.selective_over_full,
            opt(row.paper_selective_over_full, 2),
            row.selective_over_full_ray_tracing,
            row.none_over_selective,
            opt(row.paper_none_over_selective, 2),
            target
        );
    }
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
    let _ = writeln!(
        md,
        "| scene | slope (ms per %) | intercept (ms) | R² | whole screen (ms) | intercept / whole screen | R² ≥ {R2_TARGET} | intercept < {INTERCEPT_TARGET}% |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    for row in &t.coverage_fit {
        let _ = writeln!(
            md,
            "| {} | {:.3} | {:.2} | {:.4} | {:.2} | {:.2}% | {} | {} |",
            row.scene,
            row.slope_ms_per_percent,
            row.intercept_ms,
            row.r2,
            row.full_screen_ms,
            row.intercept_percent_of_full_screen,
            verdict(row.r2 >= R2_TARGET),
            verdict(row.intercept_percent_of_full_screen.abs() < INTERCEPT_TARGET)
        );
    }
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
    let _ = writeln!(
        md,
        "| scene | pixels | compared | perceptible | perceptible % | FLIP mean | PSNR (dB) | paper |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    for row in &t.figure8 {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.3}% | {:.4} | {} | {} |",
            row.scene,
            row.pixels,
            row.compared,
            row.perceptible,
            row.perceptible_percent,
            row.flip_mean,
            opt(row.psnr_db, 2),
            row.paper_perceptible_percent
                .map_or("–".into(), |p| format!("{p}% (vs Maya)"))
        );
    }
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
