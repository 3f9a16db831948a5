//! Yee's perceptual metric (H. Yee, "A Perceptual Metric for Production Testing", Journal of
//! Graphics Tools 9(4), 2004), written from the paper: luminance in cd/m² through a Laplacian
//! pyramid; per pixel a threshold from the threshold-versus-intensity function at the local
//! adaptation luminance, raised by the contrast sensitivity function and by visual masking over
//! the frequency bands; then a test of the Lab colour difference where luminance passed.

/// The viewing conditions of the metric; the defaults are the paper's.
#[derive(Clone, Copy, Debug)]
pub struct YeeSettings {
    /// Horizontal field of view of the observer, degrees.
    pub field_of_view: f32,
    pub gamma: f32,
    /// Luminance of a white pixel, cd/m².
    pub luminance: f32,
    /// Weight of the colour test (0 disables it).
    pub color_factor: f32,
}

impl Default for YeeSettings {
    fn default() -> Self {
        YeeSettings {
            field_of_view: 45.0,
            gamma: 2.2,
            luminance: 100.0,
            color_factor: 1.0,
        }
    }
}

const LEVELS: usize = 8;
/// The pyramid level whose luminance the eye adapts to (about one degree).
const ADAPTATION_LEVEL: usize = 5;

/// Threshold versus intensity (Ward Larson et al. 1997): the just-noticeable luminance
/// difference at adaptation luminance `adapt` (cd/m²).
fn tvi(adapt: f32) -> f32 {
    let r = adapt.max(1e-10).log10();
    let t = if r < -3.94 {
        -2.86
    } else if r < -1.44 {
        (0.405 * r + 1.6).powf(2.18) - 2.86
    } else if r < -0.0184 {
        r - 0.395
    } else if r < 1.9 {
        (0.249 * r + 0.65).powf(2.7) - 0.72
    } else {
        r - 1.255
    };
    10f32.powf(t)
}

/// Contrast sensitivity at `cpd` cycles per degree and adaptation luminance `lum` (Barten's
/// approximation, as the paper uses).
fn csf(cpd: f32, lum: f32) -> f32 {
    let a = 440.0 * (1.0 + 0.7 / lum).powf(-0.2);
    let b = 0.3 * (1.0 + 100.0 / lum).powf(0.15);
    a * cpd * (-b * cpd).exp() * (1.0 + 0.06 * (b * cpd).exp()).sqrt()
}

/// Threshold elevation by visual masking (Daly 1993).
fn masking(contrast: f32) -> f32 {
    let a = (392.498 * contrast).powf(0.7);
    (1.0 + (0.0153 * a).powf(4.0)).powf(0.25)
}

/// Luminance (cd/m²) and Lab of an 8-bit RGB image.
fn convert(rgb: &[[u8; 3]], s: &YeeSettings) -> (Vec<f32>, Vec<[f32; 3]>) {
    let lut: Vec<f32> = (0..256).map(|v| (v as f32 / 255.0).powf(s.gamma)).collect();
    let to_xyz = |r: f32, g: f32, b: f32| {
        [
            0.4124 * r + 0.3576 * g + 0.1805 * b,
            0.2126 * r + 0.7152 * g + 0.0722 * b,
            0.0193 * r + 0.1192 * g + 0.9505 * b,
        ]
    };
    let white = to_xyz(1.0, 1.0, 1.0);
    let f = |t: f32| {
        if t > 0.008856 {
            t.cbrt()
        } else {
            7.787 * t + 16.0 / 116.0
        }
    };
    let mut lum = Vec::with_capacity(rgb.len());
    let mut lab = Vec::with_capacity(rgb.len());
    for p in rgb {
        let xyz = to_xyz(lut[p[0] as usize], lut[p[1] as usize], lut[p[2] as usize]);
        lum.push(xyz[1] * s.luminance);
        let (fx, fy, fz) = (f(xyz[0] / white[0]), f(xyz[1] / white[1]), f(xyz[2] / white[2]));
        lab.push([116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]);
    }
    (lum, lab)
}

/// Levels 0..LEVELS of repeated 5-tap blurs at full resolution (the Gaussian pyramid; the
/// Laplacian bands are differences of consecutive levels).
fn pyramid(l: &[f32], w: usize, h: usize) -> Vec<Vec<f32>> {
    const K: [f32; 5] = [0.05, 0.25, 0.4, 0.25, 0.05];
    let mut levels = vec![l.to_vec()];
    for _ in 1..LEVELS {
        let src = levels.last().expect("level 0");
        let mut tmp = vec![0.0; w * h];
        let mut out = vec![0.0; w * h];
        for y in 0..h {
            for x in 0..w {
                tmp[y * w + x] = (0..5)
                    .map(|k| K[k] * src[y * w + (x + k).saturating_sub(2).min(w - 1)])
                    .sum();
            }
        }
        for y in 0..h {
            for x in 0..w {
                out[y * w + x] = (0..5)
                    .map(|k| K[k] * tmp[(y + k).saturating_sub(2).min(h - 1) * w + x])
                    .sum();
            }
        }
        levels.push(out);
    }
    levels
}

/// Per pixel: whether the difference between `a` and `b` (8-bit RGB, row-major, `w`×`h`) is
/// perceptible.
pub fn perceptible(a: &[[u8; 3]], b: &[[u8; 3]], w: usize, h: usize, s: &YeeSettings) -> Vec<bool> {
    assert_eq!(a.len(), w * h);
    assert_eq!(b.len(), w * h);
    let (la, laba) = convert(a, s);
    let (lb, labb) = convert(b, s);
    let (pa, pb) = (pyramid(&la, w, h), pyramid(&lb, w, h));
    let one_degree_pixels = 2.0 * (s.field_of_view.to_radians() * 0.5).tan() * 180.0 / std::f32::consts::PI;
    let pixels_per_degree = w as f32 / one_degree_pixels;
    let mut cpd = [0f32; LEVELS];
    cpd[0] = 0.5 * pixels_per_degree;
    for i in 1..LEVELS {
        cpd[i] = 0.5 * cpd[i - 1];
    }
    let csf_max = csf(3.248, 100.0);
    let freq: Vec<f32> = (0..LEVELS - 2).map(|i| csf_max / csf(cpd[i], 100.0)).collect();
    (0..w * h)
        .map(|i| {
            let adapt = (0.5 * (pa[ADAPTATION_LEVEL][i] + pb[ADAPTATION_LEVEL][i])).max(1e-5);
            let mut contrast = [0f32; LEVELS - 2];
            let mut sum = 0.0;
            for (k, c) in contrast.iter_mut().enumerate() {
                let band = ((pa[k][i] - pa[k + 1][i]).abs()).max((pb[k][i] - pb[k + 1][i]).abs());
                let base = pa[k + 2][i].abs().max(pb[k + 2][i].abs()).max(1e-5);
                *c = band / base;
                sum += *c;
            }
            let sum = sum.max(1e-5);
            let mut factor = 0.0;
            for k in 0..LEVELS - 2 {
                factor += contrast[k] * freq[k] * masking(contrast[k] * csf(cpd[k], adapt));
            }
            let factor = (factor / sum).clamp(1.0, 10.0);
            let delta = (pa[0][i] - pb[0][i]).abs();
            if delta > factor * tvi(adapt) {
                return true;
            }
            if s.color_factor <= 0.0 {
                return false;
            }
            // Colour sensitivity falls in the dark (below 10 cd/m²).
            let mut scale = s.color_factor;
            if adapt < 10.0 {
                scale *= adapt / 10.0;
            }
            scale *= scale;
            let (da, db) = (laba[i][1] - labb[i][1], laba[i][2] - labb[i][2]);
            (da * da + db * db) * scale > factor
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tvi_is_continuous_and_increasing() {
        let mut last = 0.0;
        for k in -50..50 {
            let t = tvi(10f32.powf(k as f32 / 10.0));
            assert!(t >= last * 0.999, "tvi must not fall");
            last = t;
        }
    }
}
