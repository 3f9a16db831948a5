//! The GGX lobe of glTF's metallic-roughness model in Rust: the mirror of `ggx.wgsl` (the same
//! arithmetic), for the reference and the tests.

use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// WGSL source of the lobe; `shading.wgsl` follows it.
pub const WGSL: &str = include_str!("ggx.wgsl");

/// The narrowest lobe's α (see `ggx.wgsl`).
pub const MIN_ALPHA: f32 = 1e-3;

/// Whether a surface of this roughness is glossy: its lobe is wider than [`MIN_ALPHA`] (its
/// reflection is traced by rays drawn from the lobe); a narrower one is a mirror.
pub fn is_glossy(roughness: f32) -> bool {
    roughness * roughness > MIN_ALPHA
}

/// GGX's α from glTF's perceptual roughness.
pub fn ggx_alpha(roughness: f32) -> f32 {
    (roughness * roughness).max(MIN_ALPHA)
}

/// Schlick's Fresnel from `f0` at normal incidence to 1 at grazing angles.
pub fn schlick(f0: Vec3, cos_theta: f32) -> Vec3 {
    let x = 1.0 - cos_theta.clamp(0.0, 1.0);
    f0 + (Vec3::ONE - f0) * (x * x * x * x * x)
}

/// The distribution of normals at cos θ_h = `n_dot_h`, for α² = `a2`.
pub fn ggx_d(n_dot_h: f32, a2: f32) -> f32 {
    let k = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    a2 / (PI * k * k)
}

/// Smith's Λ at cos θ = `c` (> 0).
pub fn smith_lambda(c: f32, a2: f32) -> f32 {
    let c2 = c * c;
    0.5 * ((1.0 + a2 * (1.0 - c2) / c2).sqrt() - 1.0)
}

/// The specular BRDF times π, for light `l` and eye `v` (see `ggx.wgsl`).
pub fn ggx_specular(n: Vec3, l: Vec3, v: Vec3, f0: Vec3, roughness: f32) -> Vec3 {
    let (n_dot_l, n_dot_v) = (n.dot(l), n.dot(v));
    let h_sum = l + v;
    if n_dot_l <= 0.0 || n_dot_v <= 0.0 || h_sum.dot(h_sum) < 1e-12 {
        return Vec3::ZERO;
    }
    let h = h_sum.normalize();
    let alpha = ggx_alpha(roughness);
    let a2 = alpha * alpha;
    let g2 = 1.0 / (1.0 + smith_lambda(n_dot_v, a2) + smith_lambda(n_dot_l, a2));
    let d = ggx_d(n.dot(h).max(0.0), a2);
    schlick(f0, v.dot(h)) * (PI * d * g2 / (4.0 * n_dot_l * n_dot_v))
}

/// A unit vector perpendicular to unit `n`.
fn tangent_of(n: Vec3) -> Vec3 {
    let s = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (s + n.z);
    Vec3::new(1.0 + s * n.x * n.x * a, s * n.x * n.y * a, -s * n.x)
}

/// A reflection direction drawn from the lobe's visible normals, and its estimator weight
/// F(v·h)·G2/G1(v) (0 below the surface); `sample_lobe` in `ggx.wgsl`.
pub fn sample_lobe(n: Vec3, v: Vec3, f0: Vec3, roughness: f32, u: Vec2) -> (Vec3, Vec3) {
    let alpha = ggx_alpha(roughness);
    let t = tangent_of(n);
    let b = n.cross(t);
    let v_local = Vec3::new(v.dot(t), v.dot(b), v.dot(n).max(1e-6));
    let vh = Vec3::new(alpha * v_local.x, alpha * v_local.y, v_local.z).normalize();
    let len2 = vh.x * vh.x + vh.y * vh.y;
    let t1 = if len2 > 0.0 {
        Vec3::new(-vh.y, vh.x, 0.0) / len2.sqrt()
    } else {
        Vec3::X
    };
    let t2 = vh.cross(t1);
    let r = u.x.sqrt();
    let phi = 2.0 * PI * u.y;
    let p1 = r * phi.cos();
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
    let nh = p1 * t1 + p2 * t2 + (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt() * vh;
    let m_local = Vec3::new(alpha * nh.x, alpha * nh.y, nh.z.max(0.0)).normalize();
    let m = m_local.x * t + m_local.y * b + m_local.z * n;
    let direction = (-v).reflect(m);
    let n_dot_l = n.dot(direction);
    if n_dot_l <= 0.0 {
        return (direction, Vec3::ZERO);
    }
    let a2 = alpha * alpha;
    let lambda_v = smith_lambda(v_local.z, a2);
    let g2_over_g1 = (1.0 + lambda_v) / (1.0 + lambda_v + smith_lambda(n_dot_l, a2));
    (direction, schlick(f0, v.dot(m)) * g2_over_g1)
}

/// The lobe's directional albedo by Karis' fit (`lobe_albedo` in `ggx.wgsl`).
pub fn lobe_albedo(f0: Vec3, roughness: f32, n_dot_v: f32) -> Vec3 {
    let (c0, c1) = ([-1.0, -0.0275, -0.572, 0.022], [1.0, 0.0425, 1.04, -0.04]);
    let r: [f32; 4] = std::array::from_fn(|i| roughness * c0[i] + c1[i]);
    let a004 = (r[0] * r[0]).min((-9.28 * n_dot_v.clamp(1e-4, 1.0)).exp2()) * r[0] + r[1];
    let (a, b) = (-1.04 * a004 + r[2], 1.04 * a004 + r[3]);
    (f0 * a + Vec3::splat(b)).max(Vec3::splat(1e-3))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sampling and weight agree with the BRDF: the mean weight over a grid of (u1, u2) is the
    /// lobe's directional albedo ∫ f·cos dω, found by quadrature of `ggx_specular` (a wrong
    /// density of directions or a wrong weight moves the mean).
    #[test]
    fn the_mean_sample_weight_is_the_directional_albedo_of_the_brdf() {
        let n = Vec3::Z;
        let f0 = Vec3::splat(0.04);
        for roughness in [0.2f32, 0.5, 0.9] {
            for theta_v in [0.1f32, 0.8, 1.3] {
                let v = Vec3::new(theta_v.sin(), 0.0, theta_v.cos());
                let k = 256;
                let mut mc = Vec3::ZERO;
                for j in 0..k {
                    for i in 0..k {
                        let u = Vec2::new((i as f32 + 0.5) / k as f32, (j as f32 + 0.5) / k as f32);
                        mc += sample_lobe(n, v, f0, roughness, u).1;
                    }
                }
                mc /= (k * k) as f32;
                // ∫ f·cos dω by quadrature over the hemisphere (f carries π: divide).
                let q = 512;
                let mut quad = Vec3::ZERO;
                for j in 0..q {
                    let theta = (j as f32 + 0.5) / q as f32 * PI / 2.0;
                    for i in 0..q {
                        let phi = (i as f32 + 0.5) / q as f32 * 2.0 * PI;
                        let l = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
                        let d_omega = theta.sin() * (PI / 2.0 / q as f32) * (2.0 * PI / q as f32);
                        quad += ggx_specular(n, l, v, f0, roughness) / PI * l.z * d_omega;
                    }
                }
                let err = (mc - quad).abs().max_element() / quad.max_element();
                assert!(
                    err < 0.02,
                    "roughness {roughness}, θv {theta_v}: sampled {mc} vs ∫ {quad}"
                );
                // The denoiser's fit of the same albedo (it only divides and multiplies back, so
                // that its error cancels): within a factor of 2.2 (its worst, rough and
                // grazing, is half the albedo).
                let fit = lobe_albedo(f0, roughness, theta_v.cos());
                let ratio = (fit / quad).max_element();
                assert!(
                    (1.0 / 2.2..2.2).contains(&ratio),
                    "roughness {roughness}, θv {theta_v}: fit {fit} vs ∫ {quad}"
                );
            }
        }
    }
}
