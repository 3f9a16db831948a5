//! The camera a viewer steers (`srrt view`'s window, the browser's page): fly (WASD + drag to
//! look) or orbit (drag round a target, scroll to zoom), or the view's own path when the
//! animation drives it.

use crate::scene::View;
use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Fly,
    Orbit,
    /// The view's camera path (or its fixed pose), moved by the animation's time.
    Path,
}

pub struct CameraControl {
    pub mode: Mode,
    pub eye: Vec3,
    /// Orbit centre; also where a fly camera started looking.
    pub target: Vec3,
    /// Radians about +Y (0: looking down −Z) and above the horizon.
    yaw: f32,
    pitch: f32,
    /// Scene units per second when flying.
    pub speed: f32,
}

impl CameraControl {
    pub fn new(view: &View, scene_size: f32) -> CameraControl {
        let mut c = CameraControl {
            mode: if view.path.is_some() { Mode::Path } else { Mode::Orbit },
            eye: view.eye,
            target: view.target,
            yaw: 0.0,
            pitch: 0.0,
            speed: scene_size * 0.2,
        };
        c.look_at(view.target);
        c
    }

    fn look_at(&mut self, target: Vec3) {
        let d = (target - self.eye).normalize_or(Vec3::NEG_Z);
        self.yaw = d.x.atan2(-d.z);
        self.pitch = d.y.clamp(-1.0, 1.0).asin();
    }

    fn forward(&self) -> Vec3 {
        Vec3::new(
            self.yaw.sin() * self.pitch.cos(),
            self.pitch.sin(),
            -self.yaw.cos() * self.pitch.cos(),
        )
    }

    /// Turns the camera by a mouse drag of `(dx, dy)` pixels.
    pub fn drag(&mut self, dx: f32, dy: f32) {
        let (yaw, pitch) = (dx * 0.005, -dy * 0.005);
        match self.mode {
            Mode::Fly => {
                self.yaw += yaw;
                self.pitch = (self.pitch + pitch).clamp(-1.5, 1.5);
            }
            Mode::Orbit => {
                let distance = (self.eye - self.target).length();
                self.yaw += yaw;
                self.pitch = (self.pitch + pitch).clamp(-1.5, 1.5);
                self.eye = self.target - self.forward() * distance;
            }
            Mode::Path => {}
        }
    }

    /// Zooms an orbit camera (`steps` > 0: closer).
    pub fn zoom(&mut self, steps: f32) {
        if self.mode == Mode::Orbit {
            let offset = (self.eye - self.target) * 0.9f32.powf(steps);
            self.eye = self.target + offset;
        }
    }

    /// Moves a fly camera: `along` = (right, up, forward) in −1..1, for `dt` seconds.
    pub fn fly(&mut self, along: Vec3, dt: f32) {
        if self.mode != Mode::Fly || along == Vec3::ZERO {
            return;
        }
        let forward = self.forward();
        let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
        self.eye += (right * along.x + Vec3::Y * along.y + forward * along.z) * self.speed * dt;
        self.target = self.eye + forward;
    }

    /// Switches mode, keeping the current pose.
    pub fn set_mode(&mut self, mode: Mode, current: &View) {
        if self.mode == Mode::Path {
            self.eye = current.eye;
            self.target = current.target;
            self.look_at(current.target);
        }
        self.mode = mode;
    }

    /// The view to render: the scene's `view` at `t` on its path, or this camera's pose.
    pub fn view(&self, view: &View, t: f32) -> View {
        match self.mode {
            Mode::Path => view.at(t),
            _ => View {
                eye: self.eye,
                target: self.eye + self.forward(),
                path: None,
                ..view.clone()
            },
        }
    }
}
