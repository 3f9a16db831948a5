//! Motion over time: objects that spin, orbit, bob or follow keyframes, and cameras that follow
//! a path. A [`Motion`] moves an object's placed geometry (its pose at t = 0); the renderer
//! applies it on the GPU every frame, the reference tracer through [`Scene::at`].
//!
//! [`Scene::at`]: super::Scene::at

use super::Bounds;
use glam::{EulerRot, Mat4, Quat, Vec3};
use std::f32::consts::TAU;

/// A rotation about `axis` (through the object's pivot), one turn per `period` seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spin {
    pub axis: Vec3,
    pub period: f32,
}

/// A revolution about the line through `center` along `axis`, one turn per `period` seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    pub center: Vec3,
    pub axis: Vec3,
    pub period: f32,
}

/// A back-and-forth translation `offset · sin(2π t / period)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bob {
    pub offset: Vec3,
    pub period: f32,
}

/// A pose relative to the placed object: moved by `translate`, rotated by `rotate` (degrees
/// about X, then Y, then Z) and scaled by `scale` about its pivot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Keyframe {
    pub time: f32,
    pub translate: Vec3,
    pub rotate: Vec3,
    pub scale: f32,
}

/// How one object moves. At time t its placed geometry is transformed by
/// `orbit(t) · bob(t) · keyframes(t) · spin(t)`, rotations and scales about `pivot`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Motion {
    /// The object's centre at t = 0 (its bounds' centre).
    pub pivot: Vec3,
    pub spin: Option<Spin>,
    pub orbit: Option<Orbit>,
    pub bob: Option<Bob>,
    /// Sorted by time, interpolated linearly, held before the first and after the last.
    pub keyframes: Vec<Keyframe>,
}

fn about(pivot: Vec3, m: Mat4) -> Mat4 {
    Mat4::from_translation(pivot) * m * Mat4::from_translation(-pivot)
}

fn turn(axis: Vec3, period: f32, t: f32) -> Mat4 {
    Mat4::from_axis_angle(axis.normalize_or(Vec3::Y), TAU * t / period)
}

/// Linear interpolation of `keys` (sorted by time) at `t`, held at both ends.
fn sample<K: Copy>(keys: &[K], time: impl Fn(&K) -> f32, t: f32, lerp: impl Fn(K, K, f32) -> K) -> Option<K> {
    let first = *keys.first()?;
    let last = *keys.last()?;
    if t <= time(&first) {
        return Some(first);
    }
    if t >= time(&last) {
        return Some(last);
    }
    let i = keys.partition_point(|k| time(k) <= t);
    let (a, b) = (keys[i - 1], keys[i]);
    let span = (time(&b) - time(&a)).max(1e-9);
    Some(lerp(a, b, (t - time(&a)) / span))
}

impl Motion {
    /// The object's transform at `t` seconds.
    pub fn matrix(&self, t: f32) -> Mat4 {
        let spin = self
            .spin
            .map_or(Mat4::IDENTITY, |s| about(self.pivot, turn(s.axis, s.period, t)));
        let key = sample(
            &self.keyframes,
            |k| k.time,
            t,
            |a, b, f| Keyframe {
                time: t,
                translate: a.translate.lerp(b.translate, f),
                rotate: a.rotate.lerp(b.rotate, f),
                scale: a.scale + (b.scale - a.scale) * f,
            },
        )
        .map_or(Mat4::IDENTITY, |k| {
            let r = k.rotate * (std::f32::consts::PI / 180.0);
            let rotation = Quat::from_euler(EulerRot::ZYX, r.z, r.y, r.x);
            Mat4::from_translation(k.translate)
                * about(
                    self.pivot,
                    Mat4::from_scale_rotation_translation(Vec3::splat(k.scale), rotation, Vec3::ZERO),
                )
        });
        let bob = self.bob.map_or(Mat4::IDENTITY, |b| {
            Mat4::from_translation(b.offset * (TAU * t / b.period).sin())
        });
        let orbit = self
            .orbit
            .map_or(Mat4::IDENTITY, |o| about(o.center, turn(o.axis, o.period, t)));
        orbit * bob * key * spin
    }
}

/// Samples per part of a motion when its sweep is computed: per turn, per bob, per keyframe
/// segment.
const SWEEP_SAMPLES: u32 = 64;

/// Bounds holding `b` moved by every matrix of `samples`, padded by half the farthest any
/// corner moves between two samples (what the path between them can bulge past their boxes:
/// for a rotation of a small angle the chord's sagitta is below half the chord).
fn sweep(b: Bounds, samples: impl Iterator<Item = Mat4>) -> Bounds {
    let corners = |m: Mat4| {
        let t = b.transformed(m);
        [t.min, t.max]
    };
    let (mut swept, mut step, mut last) = (None::<Bounds>, 0.0f32, None::<[Vec3; 2]>);
    for m in samples {
        let c = corners(m);
        if let Some([lo, hi]) = last {
            step = step.max(c[0].distance(lo)).max(c[1].distance(hi));
        }
        let moved = Bounds { min: c[0], max: c[1] };
        swept = Some(swept.map_or(moved, |s| Bounds::union([s, moved])));
        last = Some(c);
    }
    let s = swept.unwrap_or(b);
    Bounds {
        min: s.min - Vec3::splat(step * 0.5),
        max: s.max + Vec3::splat(step * 0.5),
    }
}

/// `SWEEP_SAMPLES + 1` times from `from` to `to`.
fn times(from: f32, to: f32) -> impl Iterator<Item = f32> {
    (0..=SWEEP_SAMPLES).map(move |i| from + (to - from) * i as f32 / SWEEP_SAMPLES as f32)
}

impl Motion {
    /// Bounds that hold the object placed at `bounds` at every time: each part of the motion
    /// swept over its whole range on its own (every spin angle, every keyframe segment, the
    /// whole bob, every orbit angle), so the box holds the path whatever the parts' periods.
    /// Larger than the path, never smaller (up to the sampling, which is padded).
    pub fn swept(&self, bounds: Bounds) -> Bounds {
        let only = |m: Motion| move |t: f32| m.matrix(t);
        let part = |m: Motion, from: f32, to: f32, b: Bounds| sweep(b, times(from, to).map(only(m)));
        let none = Motion {
            pivot: self.pivot,
            ..Default::default()
        };
        let mut b = bounds;
        if let Some(spin) = self.spin {
            b = part(
                Motion {
                    spin: Some(spin),
                    ..none.clone()
                },
                0.0,
                spin.period,
                b,
            );
        }
        if let Some(first) = self.keyframes.first() {
            let keys = Motion {
                keyframes: self.keyframes.clone(),
                ..none.clone()
            };
            // Held before the first key and after the last; each segment in between.
            let spun = b;
            b = spun.transformed(keys.matrix(first.time));
            for pair in self.keyframes.windows(2) {
                b = Bounds::union([b, part(keys.clone(), pair[0].time, pair[1].time, spun)]);
            }
        }
        if let Some(bob) = self.bob {
            b = part(
                Motion {
                    bob: Some(bob),
                    ..none.clone()
                },
                0.0,
                bob.period,
                b,
            );
        }
        if let Some(orbit) = self.orbit {
            b = part(
                Motion {
                    orbit: Some(orbit),
                    ..none
                },
                0.0,
                orbit.period,
                b,
            );
        }
        b
    }
}

/// One point of a camera path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraKey {
    pub time: f32,
    pub eye: Vec3,
    pub target: Vec3,
}

/// How a view's camera moves.
#[derive(Clone, Debug, PartialEq)]
pub enum CameraPath {
    /// Through keyframes, linearly, held before the first and after the last.
    Keyframes(Vec<CameraKey>),
    /// Round `center` at `radius` and `height` above it, looking at it, one turn per `period`.
    Orbit {
        center: Vec3,
        radius: f32,
        height: f32,
        period: f32,
    },
}

impl CameraPath {
    /// Eye and target at `t` seconds.
    pub fn at(&self, t: f32) -> (Vec3, Vec3) {
        match self {
            CameraPath::Keyframes(keys) => {
                let k = sample(
                    keys,
                    |k| k.time,
                    t,
                    |a, b, f| CameraKey {
                        time: t,
                        eye: a.eye.lerp(b.eye, f),
                        target: a.target.lerp(b.target, f),
                    },
                )
                .expect("a camera path has keyframes");
                (k.eye, k.target)
            }
            CameraPath::Orbit {
                center,
                radius,
                height,
                period,
            } => {
                let a = TAU * t / period;
                (
                    *center + Vec3::new(a.sin() * radius, *height, a.cos() * radius),
                    *center,
                )
            }
        }
    }

    /// Seconds until the path's end (keyframes) or one turn (orbit).
    pub fn duration(&self) -> f32 {
        match self {
            CameraPath::Keyframes(keys) => keys.last().map_or(0.0, |k| k.time),
            CameraPath::Orbit { period, .. } => *period,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-4
    }

    /// Every pose of every part, at any time, lies in the sweep — whatever the periods — and
    /// the sweep is not much larger than the path.
    #[test]
    fn the_swept_bounds_hold_every_pose() {
        let placed = Bounds {
            min: Vec3::new(1.0, 0.0, -0.5),
            max: Vec3::new(2.0, 0.5, 0.5),
        };
        let key = |time: f32, x: f32, rz: f32| Keyframe {
            time,
            translate: Vec3::new(x, 0.0, 0.0),
            rotate: Vec3::new(0.0, 0.0, rz),
            scale: 1.0,
        };
        let m = Motion {
            pivot: placed.center(),
            spin: Some(Spin {
                axis: Vec3::new(0.3, 1.0, 0.0),
                period: 4.0,
            }),
            orbit: Some(Orbit {
                center: Vec3::ZERO,
                axis: Vec3::Y,
                period: 7.0,
            }),
            bob: Some(Bob {
                offset: Vec3::new(0.0, 0.7, 0.0),
                period: 3.3,
            }),
            keyframes: vec![key(1.0, 0.0, 0.0), key(3.0, 4.0, -360.0), key(6.0, 1.0, 90.0)],
        };
        let swept = m.swept(placed);
        let mut path: Option<Bounds> = None;
        for i in 0..20_000 {
            let t = -5.0 + i as f32 * 0.0037;
            let pose = placed.transformed(m.matrix(t));
            assert!(swept.contains(&pose), "t = {t}: {pose:?} outside {swept:?}");
            path = Some(path.map_or(pose, |p| Bounds::union([p, pose])));
        }
        // A looser box than the path (each part swept on its own), but of its order.
        let path = path.unwrap();
        assert!(swept.diagonal() < 2.0 * path.diagonal(), "{swept:?} against {path:?}");
        let still = Motion::default();
        assert_eq!(still.swept(placed), placed, "no motion: the bounds themselves");
    }

    #[test]
    fn spin_turns_about_the_pivot_and_orbit_about_its_centre() {
        let m = Motion {
            pivot: Vec3::new(1.0, 0.0, 0.0),
            spin: Some(Spin {
                axis: Vec3::Y,
                period: 4.0,
            }),
            ..Default::default()
        };
        // A quarter turn after 1 s; the pivot stays, a point beside it goes round it.
        assert!(close(m.matrix(1.0).transform_point3(m.pivot), m.pivot));
        let p = m.matrix(1.0).transform_point3(Vec3::new(2.0, 0.0, 0.0));
        assert!(close(p, Vec3::new(1.0, 0.0, -1.0)), "{p}");
        let o = Motion {
            orbit: Some(Orbit {
                center: Vec3::ZERO,
                axis: Vec3::Y,
                period: 8.0,
            }),
            ..Default::default()
        };
        let p = o.matrix(4.0).transform_point3(Vec3::new(3.0, 1.0, 0.0));
        assert!(close(p, Vec3::new(-3.0, 1.0, 0.0)), "half a turn: {p}");
        assert!(close(o.matrix(8.0).transform_point3(Vec3::X), Vec3::X), "a whole turn");
    }

    #[test]
    fn keyframes_interpolate_and_hold() {
        let key = |time, x| Keyframe {
            time,
            translate: Vec3::new(x, 0.0, 0.0),
            rotate: Vec3::ZERO,
            scale: 1.0,
        };
        let m = Motion {
            keyframes: vec![key(1.0, 0.0), key(3.0, 4.0)],
            bob: Some(Bob {
                offset: Vec3::Y,
                period: 4.0,
            }),
            ..Default::default()
        };
        let at = |t| m.matrix(t).transform_point3(Vec3::ZERO);
        assert!(close(at(0.0), Vec3::ZERO), "held before the first key (bob at 0)");
        assert!(
            close(at(2.0), Vec3::new(2.0, 0.0, 0.0)),
            "midway, bob back at 0: {}",
            at(2.0)
        );
        assert!(
            close(at(3.0), Vec3::new(4.0, -1.0, 0.0)),
            "bob at its trough: {}",
            at(3.0)
        );
        assert!(close(at(9.0), Vec3::new(4.0, 1.0, 0.0)), "held after the last key");
    }

    #[test]
    fn camera_paths() {
        let path = CameraPath::Keyframes(vec![
            CameraKey {
                time: 0.0,
                eye: Vec3::ZERO,
                target: Vec3::Z,
            },
            CameraKey {
                time: 2.0,
                eye: Vec3::new(2.0, 0.0, 0.0),
                target: Vec3::Z,
            },
        ]);
        assert!(close(path.at(1.0).0, Vec3::X));
        assert_eq!(path.duration(), 2.0);
        let orbit = CameraPath::Orbit {
            center: Vec3::ZERO,
            radius: 2.0,
            height: 1.0,
            period: 4.0,
        };
        assert!(close(orbit.at(1.0).0, Vec3::new(2.0, 1.0, 0.0)));
    }
}
