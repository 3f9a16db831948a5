//! Arbitrary output variables: the frame's G-buffer and traced reflections as OpenEXR channels
//! beside its colour (`render --aov …`), named as compositing tools group them (`normal.X`, …).

use super::Renderer;
use crate::output::ExrChannel;
use crate::scene::Camera;
use anyhow::Result;

/// A buffer `render --aov` can write.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Aov {
    /// The shading normal (world space, turned to the viewer): normal.X, .Y, .Z; 0 off surfaces.
    Normal,
    /// Camera-space depth, world units along the view direction: depth.Z (f32); +inf off surfaces.
    Depth,
    /// The surface's reflectivity, the most it mirrors at any angle (a plain blend's ray power;
    /// for glTF materials the grazing-angle share): reflectivity.Y.
    Reflectivity,
    /// The traced reflection (linear) on the reflective pixels of a frame that traced, 0
    /// elsewhere: reflection.R, .G, .B.
    Reflection,
    /// 1 on the reflective pixels (the ones `selective` traces), 0 elsewhere: mask.Y.
    Mask,
}

/// The last frame's colour (linear, R G B A) and the buffers `aovs` name, as EXR channels.
pub fn exr_channels(renderer: &Renderer, camera: &Camera, aovs: &[Aov]) -> Result<Vec<ExrChannel>> {
    let linear = renderer.read_linear_output()?;
    let mut channels: Vec<ExrChannel> = ["R", "G", "B", "A"]
        .iter()
        .enumerate()
        .map(|(c, name)| ExrChannel::half(name, linear.iter().map(|p| p[c]).collect()))
        .collect();
    if aovs.is_empty() {
        return Ok(channels);
    }
    let g = renderer.read_gbuffer()?;
    let covered: Vec<bool> = g.position_id.iter().map(|p| p[3] >= 0.0).collect();
    let reflective: Vec<bool> = covered
        .iter()
        .zip(&g.diffuse_reflectivity)
        .map(|(&c, d)| c && d[3] > 0.0)
        .collect();
    let on_surface = |v: f32, i: usize| if covered[i] { v } else { 0.0 };
    for aov in aovs {
        match aov {
            Aov::Normal => {
                for (c, axis) in ["X", "Y", "Z"].iter().enumerate() {
                    let values = g.normal_material.iter().enumerate().map(|(i, n)| on_surface(n[c], i));
                    channels.push(ExrChannel::half(&format!("normal.{axis}"), values.collect()));
                }
            }
            Aov::Depth => {
                let values = g.position_id.iter().map(|p| {
                    if p[3] < 0.0 {
                        f32::INFINITY
                    } else {
                        -camera.view.transform_point3(glam::Vec3::new(p[0], p[1], p[2])).z
                    }
                });
                channels.push(ExrChannel::float("depth.Z", values.collect()));
            }
            Aov::Reflectivity => {
                let values = g
                    .diffuse_reflectivity
                    .iter()
                    .enumerate()
                    .map(|(i, d)| on_surface(d[3], i));
                channels.push(ExrChannel::half("reflectivity.Y", values.collect()));
            }
            Aov::Reflection => {
                let traced = renderer.read_reflections()?;
                for (c, name) in ["R", "G", "B"].iter().enumerate() {
                    let values = (0..covered.len()).map(|i| match &traced {
                        Some(r) if reflective[i] => r[i][c],
                        _ => 0.0,
                    });
                    channels.push(ExrChannel::half(&format!("reflection.{name}"), values.collect()));
                }
            }
            Aov::Mask => {
                let values = reflective.iter().map(|&r| if r { 1.0 } else { 0.0 });
                channels.push(ExrChannel::half("mask.Y", values.collect()));
            }
        }
    }
    Ok(channels)
}
