//! Procedural meshes for built-in scenes and scene files: quad, cube, UV sphere.

use super::Mesh;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// A unit square in the XZ plane (y = 0) centred on the origin, facing +Y, uv over [0, 1]².
pub fn quad(name: &str, material: u32) -> Mesh {
    let positions = vec![
        Vec3::new(-0.5, 0.0, -0.5),
        Vec3::new(0.5, 0.0, -0.5),
        Vec3::new(0.5, 0.0, 0.5),
        Vec3::new(-0.5, 0.0, 0.5),
    ];
    let uvs = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(0.0, 1.0),
    ];
    Mesh {
        name: name.into(),
        normals: vec![Vec3::Y; 4],
        positions,
        uvs,
        triangles: vec![[0, 2, 1], [0, 3, 2]],
        triangle_materials: vec![material; 2],
        motion: None,
    }
}

/// The cube [−½, ½]³ with flat faces (24 vertices, 12 triangles).
pub fn cube(name: &str, material: u32) -> Mesh {
    let mut mesh = Mesh {
        name: name.into(),
        ..Default::default()
    };
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut n = Vec3::ZERO;
            n[axis] = sign;
            let u = Vec3::from_array(std::array::from_fn(|i| if i == (axis + 1) % 3 { 1.0 } else { 0.0 }));
            let v = n.cross(u);
            let base = mesh.positions.len() as u32;
            for (du, dv) in [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)] {
                mesh.positions.push(n * 0.5 + u * du + v * dv);
                mesh.normals.push(n);
                mesh.uvs.push(Vec2::new(du + 0.5, dv + 0.5));
            }
            mesh.triangles.push([base, base + 1, base + 2]);
            mesh.triangles.push([base, base + 2, base + 3]);
        }
    }
    mesh.triangle_materials = vec![material; mesh.triangles.len()];
    mesh
}

/// A unit-radius UV sphere: `segments` around, `rings` from pole to pole, no degenerate
/// triangles at the poles; `segments · (2·rings − 2)` triangles.
pub fn sphere(name: &str, material: u32, segments: u32, rings: u32) -> Mesh {
    let (segments, rings) = (segments.max(3), rings.max(2));
    let mut mesh = Mesh {
        name: name.into(),
        ..Default::default()
    };
    for r in 0..=rings {
        let theta = PI * r as f32 / rings as f32;
        for s in 0..=segments {
            let phi = 2.0 * PI * s as f32 / segments as f32;
            let n = Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin());
            mesh.positions.push(n);
            mesh.normals.push(n);
            mesh.uvs
                .push(Vec2::new(s as f32 / segments as f32, r as f32 / rings as f32));
        }
    }
    let row = segments + 1;
    for r in 0..rings {
        for s in 0..segments {
            let (a, b) = (r * row + s, r * row + s + 1);
            let (c, d) = (a + row, b + row);
            if r != 0 {
                mesh.triangles.push([a, c, b]);
            }
            if r != rings - 1 {
                mesh.triangles.push([b, c, d]);
            }
        }
    }
    mesh.triangle_materials = vec![material; mesh.triangles.len()];
    mesh
}
