//! Wavefront OBJ + MTL through `tobj`.
//!
//! MTL mapping: `Kd` diffuse, `map_Kd` diffuse texture (sRGB), `map_d` alpha mask (alpha-tested
//! at 0.5), `Ks`/`Ns` specular colour and exponent. MTL has no reflectivity; a non-standard
//! `refl R` line is read when present, otherwise reflectivity is 0 and a scene file sets it.

use super::texture::TextureCache;
use super::{Material, Mesh, SceneBuilder};
use anyhow::{Context, Result, bail};
use glam::{Vec2, Vec3};
use std::io::Cursor;
use std::path::Path;

pub fn load(path: &Path) -> Result<SceneBuilder> {
    let text =
        super::files::read_to_string(path).with_context(|| format!("cannot read OBJ file {}", path.display()))?;
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    // tobj indexes (and overflows) on face indices out of range: refuse those lines first.
    if let Some((line, what)) = diagnose(&text) {
        bail!("{}:{}: {}", path.display(), line, what);
    }
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let (models, materials) = tobj::load_obj_buf(&mut Cursor::new(text.as_bytes()), &options, |mtl| {
        load_mtl(&dir.join(mtl))
    })
    .map_err(|e| match diagnose(&text) {
        Some((line, what)) => anyhow::anyhow!("{}:{}: {}", path.display(), line, what),
        None => anyhow::anyhow!("{}: malformed OBJ ({e})", path.display()),
    })?;

    let mut builder = SceneBuilder::default();
    let mut cache = TextureCache::default();
    let materials = match materials {
        Ok(m) => m,
        Err(e) => {
            if text.lines().any(|l| l.trim_start().starts_with("mtllib")) {
                log::warn!(
                    "{}: its material library could not be read ({e}); using a default material",
                    path.display()
                );
            }
            Vec::new()
        }
    };
    for m in &materials {
        let material = convert_material(m, &dir, &mut builder, &mut cache);
        builder.add_material(material);
    }
    let default_material = if models.iter().any(|m| m.mesh.material_id.is_none()) || materials.is_empty() {
        builder.add_material(Material::new("default", Vec3::splat(0.8)))
    } else {
        0
    };

    let mut non_finite = false;
    for model in models {
        let m = model.mesh;
        let n = m.positions.len() / 3;
        let positions: Vec<Vec3> = m
            .positions
            .chunks_exact(3)
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect();
        let normals: Vec<Vec3> = if m.normals.len() == m.positions.len() {
            m.normals.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])).collect()
        } else {
            vec![Vec3::ZERO; n] // finish() fills in face normals
        };
        // OBJ's v runs bottom-up; images are stored top-down.
        let uvs: Vec<Vec2> = if m.texcoords.len() == n * 2 {
            m.texcoords
                .chunks_exact(2)
                .map(|t| Vec2::new(t[0], 1.0 - t[1]))
                .collect()
        } else {
            vec![Vec2::ZERO; n]
        };
        non_finite |= !(positions.iter().all(|p| p.is_finite()) && normals.iter().all(|p| p.is_finite()));
        let triangles: Vec<[u32; 3]> = m.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
        let material = m.material_id.map(|i| i as u32).unwrap_or(default_material);
        builder.meshes.push(Mesh {
            name: model.name,
            positions,
            normals,
            uvs,
            triangle_materials: vec![material; triangles.len()],
            triangles,
            motion: None,
        });
    }
    if non_finite && let Some((line, what)) = diagnose(&text) {
        bail!("{}:{}: {}", path.display(), line, what);
    }
    Ok(builder)
}

fn convert_material(m: &tobj::Material, dir: &Path, builder: &mut SceneBuilder, cache: &mut TextureCache) -> Material {
    let mut out = Material::new(&m.name, m.diffuse.map(Vec3::from).unwrap_or(Vec3::splat(0.8)));
    out.specular = m.specular.map(Vec3::from).unwrap_or(Vec3::ZERO);
    out.shininess = m.shininess.unwrap_or(16.0).max(1.0);
    out.reflectivity = m
        .unknown_param
        .get("refl")
        .and_then(|r| r.trim().parse::<f32>().ok())
        .unwrap_or(0.0)
        .clamp(0.0, 1.0);
    if let Some(t) = &m.diffuse_texture {
        out.diffuse_texture = cache.get(builder, &dir.join(t), true);
        if out.diffuse_texture.is_some() && m.diffuse.is_none() {
            out.diffuse = Vec3::ONE;
        }
    }
    if let Some(t) = &m.dissolve_texture {
        out.alpha_texture = cache.get(builder, &dir.join(t), false);
        if out.alpha_texture.is_some() {
            out.alpha_cutoff = 0.5;
        }
    }
    out
}

/// An MTL file through tobj, after the checks tobj does not make (it panics on a colour line of
/// fewer than three numbers); a problem is logged with its file and line, and the library
/// reads as missing (the OBJ falls back to a default material).
fn load_mtl(path: &Path) -> tobj::MTLLoadResult {
    let text = super::files::read_to_string(path).map_err(|_| tobj::LoadError::OpenFileFailed)?;
    for (i, raw) in text.lines().enumerate() {
        let mut words = raw.split('#').next().unwrap_or("").split_whitespace();
        let Some(key) = words.next() else { continue };
        let colour = matches!(key, "Ka" | "Kd" | "Ks" | "Ke" | "Tf" | "Kt");
        let numbers = words.filter(|w| w.parse::<f32>().is_ok()).count();
        if colour && numbers < 3 {
            log::warn!(
                "{}:{}: {key} needs three numbers (r g b): '{raw}'",
                path.display(),
                i + 1
            );
            return Err(tobj::LoadError::MaterialParseError);
        }
    }
    tobj::load_mtl_buf(&mut Cursor::new(text.as_bytes()))
}

/// Finds the first line of an OBJ that a loader cannot use, for an error that names it.
pub fn diagnose(text: &str) -> Option<(usize, String)> {
    let (mut nv, mut nt, mut nn) = (0i64, 0i64, 0i64);
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        let mut words = line.split_whitespace();
        let Some(kind) = words.next() else { continue };
        let args: Vec<&str> = words.collect();
        let numbers = |need: usize, what: &str| -> Option<String> {
            if args.len() < need {
                return Some(format!(
                    "expected {need} numbers for {what}, found {}: '{raw}'",
                    args.len()
                ));
            }
            for a in &args {
                match a.parse::<f32>() {
                    Ok(v) if v.is_finite() => {}
                    Ok(_) => return Some(format!("{what} has a non-finite value '{a}'")),
                    Err(_) => return Some(format!("{what} has '{a}' where a number was expected")),
                }
            }
            None
        };
        let problem = match kind {
            "v" => {
                nv += 1;
                numbers(3, "vertex position")
            }
            "vt" => {
                nt += 1;
                numbers(1, "texture coordinate")
            }
            "vn" => {
                nn += 1;
                numbers(3, "vertex normal")
            }
            "f" => {
                if args.len() < 3 {
                    Some(format!("a face needs at least 3 vertices, found {}", args.len()))
                } else {
                    args.iter().find_map(|a| face_vertex_problem(a, [nv, nt, nn]))
                }
            }
            _ => None,
        };
        if let Some(p) = problem {
            return Some((i + 1, p));
        }
    }
    None
}

fn face_vertex_problem(vertex: &str, counts: [i64; 3]) -> Option<String> {
    for (k, part) in vertex.split('/').enumerate().take(3) {
        if part.is_empty() && k > 0 {
            continue;
        }
        let what = ["vertex", "texture coordinate", "normal"][k];
        let Ok(index) = part.parse::<i64>() else {
            return Some(format!(
                "face vertex '{vertex}' has '{part}' where a {what} index was expected"
            ));
        };
        let resolved = if index < 0 { counts[k] + index + 1 } else { index };
        if resolved < 1 || resolved > counts[k] {
            return Some(format!(
                "face vertex '{vertex}' refers to {what} {index}, but only {} are defined above",
                counts[k]
            ));
        }
    }
    None
}
