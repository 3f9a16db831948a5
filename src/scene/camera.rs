//! The pinhole camera: a view and an image size, with the rays through its pixel centres as the
//! rasterizer samples them.

use super::{Bounds, View};
use glam::{Mat4, Vec3};

/// A pinhole camera for one view and image size. Pixel (x, y) has its centre at
/// NDC ((x + ½)/w·2 − 1, 1 − (y + ½)/h·2), as the rasterizer samples it.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    pub eye: Vec3,
    pub view: Mat4,
    pub proj: Mat4,
    pub width: u32,
    pub height: u32,
}

impl Camera {
    pub fn new(view: &View, width: u32, height: u32, bounds: Bounds) -> Camera {
        let forward = (view.target - view.eye).normalize_or(Vec3::NEG_Z);
        let up = if forward.cross(view.up).length_squared() < 1e-8 {
            forward.any_orthonormal_vector()
        } else {
            view.up
        };
        let view_m = glam::camera::rh::view::look_at_mat4(view.eye, view.eye + forward, up);
        // Near and far planes from the scene's extent seen from the eye.
        let far_dist = (view.eye - bounds.center()).length() + bounds.diagonal() * 0.5;
        let far = (far_dist * 1.05).max(1e-2);
        let near = (far * 2e-5).max(1e-4);
        let aspect = width as f32 / height.max(1) as f32;
        // wgpu NDC: z in [0, 1], y up — glam's "directx" convention. Reversed depth (the near
        // plane at 1, the far at 0; the G-buffer keeps the greater): a float depth buffer then
        // keeps its precision far away, where standard depth let surfaces a few centimetres in
        // front of Sponza's far wall fight with it.
        let proj = glam::camera::rh::proj::directx::perspective(view.fov_y_deg.to_radians(), aspect, far, near);
        Camera {
            eye: view.eye,
            view: view_m,
            proj,
            width,
            height,
        }
    }

    pub fn view_proj(&self) -> Mat4 {
        self.proj * self.view
    }

    /// The angle one pixel spans vertically (radians, small-angle): a ray cone's width per unit
    /// of distance travelled, for texture filtering at reflected hits.
    pub fn pixel_angle(&self) -> f32 {
        2.0 / (self.proj.y_axis.y * self.height.max(1) as f32)
    }

    /// The normalised direction of the primary ray through the point (x, y) in pixels
    /// (pixel centres at +½), from the camera basis (no matrix inverse: exact to rounding).
    pub fn ray_direction(&self, x: f32, y: f32) -> Vec3 {
        let ndc_x = (x + 0.5) / self.width as f32 * 2.0 - 1.0;
        let ndc_y = 1.0 - (y + 0.5) / self.height as f32 * 2.0;
        // Rows of the view matrix are the camera's right, up and backward axes.
        let right = self.view.row(0).truncate();
        let up = self.view.row(1).truncate();
        let back = self.view.row(2).truncate();
        let (sx, sy) = (1.0 / self.proj.x_axis.x, 1.0 / self.proj.y_axis.y);
        (right * (ndc_x * sx) + up * (ndc_y * sy) - back).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Bounds, View};

    #[test]
    fn centre_ray_looks_at_the_target_and_corners_span_the_fov() {
        let view = View {
            name: "v".into(),
            eye: Vec3::new(1.0, 2.0, 3.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_deg: 60.0,
            path: None,
        };
        let bounds = Bounds {
            min: Vec3::splat(-1.0),
            max: Vec3::splat(1.0),
        };
        let cam = Camera::new(&view, 101, 51, bounds);
        let forward = (view.target - view.eye).normalize();
        assert!(cam.ray_direction(50.0, 25.0).dot(forward) > 1.0 - 1e-6);
        // The top and bottom pixel-row centres are half a pixel inside the vertical fov.
        let (top, bottom) = (cam.ray_direction(50.0, -0.5), cam.ray_direction(50.0, 50.5));
        assert!((top.angle_between(bottom).to_degrees() - 60.0).abs() < 1e-3);
        assert!(top.y > bottom.y, "row 0 is the top of the image");
    }

    /// Reversed depth: the near plane at 1, the far at 0, and two surfaces 2 cm apart 30 m off
    /// (a far 60 m away) thousands of float steps apart, where standard depth put them less
    /// than one step apart (they fought in the G-buffer).
    #[test]
    fn depth_is_reversed_and_tells_centimetres_apart_far_off() {
        let view = View {
            name: "v".into(),
            eye: Vec3::ZERO,
            target: Vec3::NEG_Z,
            up: Vec3::Y,
            fov_y_deg: 60.0,
            path: None,
        };
        let bounds = Bounds {
            min: Vec3::new(-1.0, -1.0, -57.0),
            max: Vec3::new(1.0, 1.0, -1.0),
        };
        let cam = Camera::new(&view, 64, 64, bounds);
        let depth = |d: f32| {
            let c = cam.view_proj() * glam::Vec4::new(0.0, 0.0, -d, 1.0);
            c.z / c.w
        };
        assert!(
            depth(0.01) > depth(1.0) && depth(1.0) > depth(50.0),
            "nearer is greater"
        );
        assert!(depth(50.0) > 0.0 && depth(0.01) < 1.0);
        let (a, b) = (depth(30.0), depth(30.02));
        let steps = (a - b) / (a * f32::EPSILON);
        assert!(steps > 1000.0, "{steps} float steps between 30 m and 30.02 m");
    }
}
