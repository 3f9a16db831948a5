//! The reference's one geometric query, the nearest hit of a ray: through Embree 3 (cargo
//! feature `embree`, the default) or Embree 4 (feature `embree4`), or, in a build with neither,
//! through a BVH of `obvhs` walked on the CPU (Möller–Trumbore hits, the test Embree's own
//! intersector makes). All answer the same (a test checks them against each other where Embree
//! is built in); Embree is faster.

use glam::Vec3;
use std::time::Instant;

/// A nearest hit: the triangle, the distance, and the barycentrics (u, v) of the hit point
/// p = (1 − u − v)·a + u·b + v·c.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub triangle: u32,
    pub t: f32,
    pub u: f32,
    pub v: f32,
}

/// What the reference traces through, built over one scene's triangles.
pub trait Accel: Sync {
    /// The nearest hit of o + t·d with t > `t_min`.
    fn first_hit(&self, o: Vec3, d: Vec3, t_min: f32) -> Option<Hit>;
}

/// The ray tracer this build uses, for reports ("Embree", "obvhs").
pub const ENGINE: &str = if cfg!(feature = "embree") {
    "Embree"
} else if cfg!(feature = "embree4") {
    "Embree 4"
} else {
    "obvhs"
};

/// Builds the acceleration structure over `triangles` (indices into `positions`; triangle id =
/// position in the list) and runs `f` with it; returns what `f` returns and the build's ms, or
/// the library's error (Embree 4 reports its failures: building, or tracing a ray).
pub fn with_accel<R>(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    f: impl FnOnce(&dyn Accel) -> R,
) -> anyhow::Result<(R, f64)> {
    #[cfg(feature = "embree")]
    {
        embree_backend::with_accel(positions, triangles, f)
    }
    #[cfg(all(feature = "embree4", not(feature = "embree")))]
    {
        embree4_backend::with_accel(positions, triangles, f)
    }
    #[cfg(not(any(feature = "embree", feature = "embree4")))]
    {
        Ok(with_obvhs(positions, triangles, f))
    }
}

/// The portable backend, whatever the build (the cross-check test uses it beside Embree).
pub fn with_obvhs<R>(positions: &[Vec3], triangles: &[[u32; 3]], f: impl FnOnce(&dyn Accel) -> R) -> (R, f64) {
    let start = Instant::now();
    let accel = obvhs_backend::ObvhsAccel::new(positions, triangles);
    let build_ms = start.elapsed().as_secs_f64() * 1e3;
    (f(&accel), build_ms)
}

mod obvhs_backend {
    use super::{Accel, Hit};
    use glam::{Vec3, Vec3A};
    use obvhs::BvhBuildParams;
    use obvhs::bvh2::Bvh2;
    use obvhs::bvh2::builder::build_bvh2_from_tris;
    use obvhs::ray::{Ray, RayHit};
    use obvhs::triangle::Triangle;

    pub struct ObvhsAccel {
        bvh: Bvh2,
        /// The triangles in the BVH's primitive order, with their ids.
        triangles: Vec<(Triangle, u32)>,
    }

    impl ObvhsAccel {
        pub fn new(positions: &[Vec3], triangles: &[[u32; 3]]) -> ObvhsAccel {
            let tris: Vec<Triangle> = triangles
                .iter()
                .map(|t| {
                    let [v0, v1, v2] = t.map(|i| Vec3A::from(positions[i as usize]));
                    Triangle { v0, v1, v2 }
                })
                .collect();
            let bvh = if tris.is_empty() {
                Bvh2::default()
            } else {
                build_bvh2_from_tris(&tris, BvhBuildParams::medium_build(), &mut Default::default())
            };
            let triangles = bvh.primitive_indices.iter().map(|&i| (tris[i as usize], i)).collect();
            ObvhsAccel { bvh, triangles }
        }
    }

    impl Accel for ObvhsAccel {
        fn first_hit(&self, o: Vec3, d: Vec3, t_min: f32) -> Option<Hit> {
            if self.triangles.is_empty() {
                return None;
            }
            let ray = Ray::new(o.into(), d.into(), t_min, f32::INFINITY);
            let mut hit = RayHit::none();
            if !self
                .bvh
                .ray_traverse(ray, &mut hit, |r, i| self.triangles[i].0.intersect(r))
            {
                return None;
            }
            let (tri, id) = self.triangles[hit.primitive_id as usize];
            let [a, b, c] = [tri.v0, tri.v1, tri.v2].map(Vec3::from);
            let [_, u, v] = crate::reference::barycentric([a, b, c], o + d * hit.t);
            Some(Hit {
                triangle: id,
                t: hit.t,
                u,
                v,
            })
        }
    }
}

#[cfg(feature = "embree")]
mod embree_backend {
    use super::{Accel, Hit};
    use cgmath::{Vector3, Vector4};
    use embree::{Device, Geometry, IntersectContext, Ray, RayHit, TriangleMesh};
    use glam::Vec3;
    use std::time::Instant;

    struct EmbreeAccel<'a>(&'a embree::CommittedScene<'a>);

    impl Accel for EmbreeAccel<'_> {
        fn first_hit(&self, o: Vec3, d: Vec3, t_min: f32) -> Option<Hit> {
            let v3 = |v: Vec3| Vector3::new(v.x, v.y, v.z);
            let mut rh = RayHit::new(Ray::segment(v3(o), v3(d), t_min, f32::INFINITY));
            self.0.intersect(&mut IntersectContext::incoherent(), &mut rh);
            rh.hit.hit().then_some(Hit {
                triangle: rh.hit.primID,
                t: rh.ray.tfar,
                u: rh.hit.u,
                v: rh.hit.v,
            })
        }
    }

    pub fn with_accel<R>(
        positions: &[Vec3],
        triangles: &[[u32; 3]],
        f: impl FnOnce(&dyn Accel) -> R,
    ) -> anyhow::Result<(R, f64)> {
        let device = Device::new();
        let start = Instant::now();
        // One geometry: Embree's primID is the triangle's place in `triangles`.
        let mut mesh = TriangleMesh::unanimated(&device, triangles.len(), positions.len());
        {
            let mut vertices = mesh.vertex_buffer.map();
            for (i, p) in positions.iter().enumerate() {
                vertices[i] = Vector4::new(p.x, p.y, p.z, 0.0);
            }
            let mut indices = mesh.index_buffer.map();
            for (i, t) in triangles.iter().enumerate() {
                indices[i] = Vector3::new(t[0], t[1], t[2]);
            }
        }
        let mut geometry = Geometry::Triangle(mesh);
        geometry.commit();
        let mut scene = embree::Scene::new(&device);
        scene.attach_geometry(geometry);
        let committed = scene.commit();
        let build_ms = start.elapsed().as_secs_f64() * 1e3;
        Ok((f(&EmbreeAccel(&committed)), build_ms))
    }
}

#[cfg(all(feature = "embree4", not(feature = "embree")))]
mod embree4_backend {
    use super::{Accel, Hit};
    use embree4_rs::geometry::TriangleMeshGeometry;
    use embree4_rs::{CommittedScene, Device, Scene, SceneOptions};
    use embree4_sys::RTCRay;
    use glam::Vec3;
    use std::sync::Mutex;
    use std::time::Instant;

    /// The scene, and the first error Embree reported while tracing (a ray that failed is
    /// answered as a miss; `with_accel` then returns the error instead of the result).
    struct Embree4Accel(CommittedScene, Mutex<Option<String>>);

    impl Accel for Embree4Accel {
        fn first_hit(&self, o: Vec3, d: Vec3, t_min: f32) -> Option<Hit> {
            let ray = RTCRay {
                org_x: o.x,
                org_y: o.y,
                org_z: o.z,
                tnear: t_min,
                dir_x: d.x,
                dir_y: d.y,
                dir_z: d.z,
                time: 0.0,
                tfar: f32::INFINITY,
                mask: u32::MAX,
                id: 0,
                flags: 0,
            };
            let hit = match self.0.intersect_1(ray, None) {
                Ok(hit) => hit?,
                Err(e) => {
                    let mut first = self.1.lock().unwrap_or_else(|p| p.into_inner());
                    first.get_or_insert_with(|| format!("{e:?}"));
                    return None;
                }
            };
            Some(Hit {
                triangle: hit.hit.primID,
                t: hit.ray.tfar,
                u: hit.hit.u,
                v: hit.hit.v,
            })
        }
    }

    pub fn with_accel<R>(
        positions: &[Vec3],
        triangles: &[[u32; 3]],
        f: impl FnOnce(&dyn Accel) -> R,
    ) -> anyhow::Result<(R, f64)> {
        let start = Instant::now();
        let build = || -> anyhow::Result<CommittedScene> {
            let device = Device::try_new(None)?;
            let vertices: Vec<(f32, f32, f32)> = positions.iter().map(|p| (p.x, p.y, p.z)).collect();
            let indices: Vec<(u32, u32, u32)> = triangles.iter().map(|t| (t[0], t[1], t[2])).collect();
            // One geometry: Embree's primID is the triangle's place in `triangles`.
            let mesh = TriangleMeshGeometry::try_new(&device, &vertices, &indices)?;
            let scene = Scene::try_new(device, SceneOptions::default())?;
            scene.attach_geometry(&mesh)?;
            scene.commit()
        };
        let committed = build().map_err(|e| anyhow::anyhow!("Embree 4 could not build the scene: {e}"))?;
        let build_ms = start.elapsed().as_secs_f64() * 1e3;
        let accel = Embree4Accel(committed, Mutex::new(None));
        let result = f(&accel);
        match accel.1.into_inner().unwrap_or_else(|p| p.into_inner()) {
            Some(e) => anyhow::bail!("Embree 4 failed to trace a ray: {e}"),
            None => Ok((result, build_ms)),
        }
    }
}
