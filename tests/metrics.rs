//! The image metrics: what must and must not be perceptible, and the compare command.

use image::{Rgb, RgbImage};
use srrt::metrics::compare;

/// A smooth gradient with a sharp dark bar: something with both low and high contrast.
fn picture(shift: u32) -> RgbImage {
    RgbImage::from_fn(160, 120, |x, y| {
        if (60 + shift..64 + shift).contains(&x) {
            Rgb([20, 20, 30])
        } else {
            Rgb([(60 + x) as u8, (80 + y) as u8, 140])
        }
    })
}

fn brighten(img: &RgbImage, amount: i32) -> RgbImage {
    RgbImage::from_fn(img.width(), img.height(), |x, y| {
        Rgb(img.get_pixel(x, y).0.map(|c| (c as i32 + amount).clamp(0, 255) as u8))
    })
}

/// Adds a deterministic ±`amplitude` pattern.
fn perturb(img: &RgbImage, amplitude: i32) -> RgbImage {
    RgbImage::from_fn(img.width(), img.height(), |x, y| {
        let n = ((x * 7919 + y * 104_729) % 17) as i32 - 8;
        Rgb(img
            .get_pixel(x, y)
            .0
            .map(|c| (c as i32 + n * amplitude / 8).clamp(0, 255) as u8))
    })
}

#[test]
fn identical_images_differ_nowhere() {
    let a = picture(0);
    let (c, _) = compare(&a, &a, None).unwrap();
    assert_eq!((c.perceptible, c.flip_mean, c.psnr_db), (0, 0.0, None));
    assert_eq!(c.pixels, 160 * 120);
}

#[test]
fn a_one_level_brightness_change_is_not_perceptible() {
    let a = picture(0);
    let (c, _) = compare(&a, &brighten(&a, 1), None).unwrap();
    assert_eq!(c.perceptible, 0, "{c}");
    assert!(c.flip_mean > 0.0 && c.psnr_db.unwrap() > 45.0);
}

#[test]
fn a_one_pixel_shift_of_a_sharp_edge_is_perceptible() {
    let (c, _) = compare(&picture(0), &picture(1), None).unwrap();
    assert!(c.perceptible >= 120, "the shifted bar's edges: {c}");
}

#[test]
fn figures_grow_with_the_perturbation() {
    let a = picture(0);
    let mut last = compare(&a, &a, None).unwrap().0;
    for amplitude in [4, 8, 16, 32, 64] {
        let (c, _) = compare(&a, &perturb(&a, amplitude), None).unwrap();
        assert!(c.perceptible >= last.perceptible, "amplitude {amplitude}: {c}");
        assert!(c.flip_mean > last.flip_mean, "amplitude {amplitude}: {c}");
        last = c;
    }
    assert!(last.perceptible > 1000, "a strong perturbation is seen: {last}");
}

#[test]
fn a_mask_restricts_every_figure() {
    let a = picture(0);
    let b = picture(1);
    // Compare only the left quarter, away from the bar.
    let mask = image::GrayImage::from_fn(160, 120, |x, _| image::Luma([if x < 40 { 255 } else { 0 }]));
    let (c, _) = compare(&a, &b, Some(&mask)).unwrap();
    assert_eq!(c.pixels, 40 * 120);
    assert_eq!((c.perceptible, c.psnr_db), (0, None));
    assert!(
        compare(&a, &RgbImage::new(10, 10), None)
            .unwrap_err()
            .to_string()
            .contains("differ in size")
    );
}

#[test]
fn compare_command_prints_json_and_writes_the_error_maps() {
    let dir = tempfile::tempdir().unwrap();
    let (pa, pb, diff, seen) = (
        dir.path().join("a.png"),
        dir.path().join("b.png"),
        dir.path().join("d.png"),
        dir.path().join("p.png"),
    );
    picture(0).save(&pa).unwrap();
    picture(1).save(&pb).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_srrt"))
        .args([
            "compare",
            pa.to_str().unwrap(),
            pb.to_str().unwrap(),
            "--json",
            "--diff",
            diff.to_str().unwrap(),
            "--perceptible",
            seen.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["perceptible"].as_u64().unwrap() > 0 && v["flip_mean"].as_f64().unwrap() > 0.0);
    assert_eq!(image::open(&diff).unwrap().width(), 160);
    // The perceptible map marks exactly the pixels counted (the picture has no pure red).
    let red = image::open(&seen)
        .unwrap()
        .to_rgb8()
        .pixels()
        .filter(|p| p.0 == [255, 0, 0])
        .count();
    assert_eq!(red as u64, v["perceptible"].as_u64().unwrap());
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_srrt"))
        .args(["compare", pa.to_str().unwrap(), "/nonexistent.png"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent.png"));
}
