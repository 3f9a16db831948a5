//! The sRGB transfer functions, below everything that reads or writes colours: the scene's
//! textures (mip filtering in linear space), the renderer's output and the reference.

use glam::Vec3;

/// Linear to sRGB-encoded (both in 0‥1; the input is clamped).
pub fn linear_to_srgb(c: f32) -> f32 {
    let x = c.clamp(0.0, 1.0);
    if x <= 0.0031308 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// sRGB-encoded to linear (both in 0‥1).
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear colour to 8-bit sRGB, rounding to nearest.
pub fn encode_srgb8(c: Vec3) -> [u8; 3] {
    c.to_array().map(|v| (linear_to_srgb(v) * 255.0 + 0.5) as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_every_8_bit_value() {
        for v in 0..=255u8 {
            let linear = srgb_to_linear(v as f32 / 255.0);
            assert_eq!(encode_srgb8(Vec3::splat(linear))[0], v);
        }
    }
}
