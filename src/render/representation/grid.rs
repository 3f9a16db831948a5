//! The scene box and axis conventions shared by the voxels and the A-buffers (`grid.wgsl`),
//! mirrored for tests and debug images.

use crate::scene::SceneBox;
use bytemuck::{Pod, Zeroable};
use glam::{UVec3, Vec3, Vec3Swizzles};

pub const WGSL: &str = include_str!("grid.wgsl");
/// Voxels per side of a brick of the occupancy level (`BRICK` in `grid.wgsl`).
pub const BRICK: u64 = 4;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Debug)]
pub struct GridUniform {
    pub box_min: [f32; 3],
    pub box_size: f32,
    pub voxels: u32,
    pub abuffer: u32,
    pub all_axes: u32,
    pub _pad: u32,
}

impl GridUniform {
    pub fn new(scene_box: SceneBox, voxels: u32, abuffer: u32, all_axes: bool) -> Self {
        GridUniform {
            box_min: scene_box.min.into(),
            box_size: scene_box.size,
            voxels,
            abuffer,
            all_axes: all_axes as u32,
            _pad: 0,
        }
    }
}

/// (u, v, w) of `p` for the projection down `axis` (see `grid.wgsl`), in any precision.
pub fn to_uvw<V: Vec3Swizzles>(p: V, axis: usize) -> V {
    match axis {
        0 => p.yzx(),
        1 => p.zxy(),
        _ => p,
    }
}

/// The point whose (u, v, w) for the projection down `axis` is `q` (inverse of [`to_uvw`]).
pub fn from_uvw<V: Vec3Swizzles>(q: V, axis: usize) -> V {
    match axis {
        0 => q.zxy(),
        1 => q.yzx(),
        _ => q,
    }
}

pub fn voxel_index(cell: UVec3, n: u32) -> usize {
    ((cell.z * n + cell.y) * n + cell.x) as usize
}

/// The axis of the largest |component| of `n`, ties to the lower axis, as `largest_axis` in
/// `grid.wgsl`: the projection a triangle of normal `n` is rasterized along.
pub fn largest_axis(n: Vec3) -> usize {
    let a = n.abs();
    if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    }
}

/// The dominant axis of a packed voxel state, as `dominant_axis` in `grid.wgsl`.
pub fn dominant_axis(state: u32) -> usize {
    let [x, y, z, _] = state.to_le_bytes();
    largest_axis(Vec3::new(x as f32, y as f32, z as f32))
}

/// The voxel's fragment count (saturating at 127); 0 means empty.
pub fn voxel_count(state: u32) -> u32 {
    (state >> 24) & 0x7f
}

/// Whether the voxel holds moving fragments (selective refresh; bit 31).
pub fn holds_moving_fragments(state: u32) -> bool {
    state >> 31 == 1
}
