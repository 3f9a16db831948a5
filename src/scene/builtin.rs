//! The built-in scenes after the paper's figures. `sphere` and `teapot` are embedded and work
//! anywhere; `sponza` reads Crytek Sponza from disk (see [`sponza_dir`]). Each has a moving
//! variant, `NAME-animated`: the same scene plus what moves (see `builtin/*_animated.toml`).
//! `glossy`, embedded too, shows glTF's metallic-roughness model: balls of every roughness.

use super::Scene;
use super::description;
use anyhow::{Result, bail};
use std::path::{Path, PathBuf};

pub const NAMES: [&str; 7] = [
    "sphere",
    "teapot",
    "sponza",
    "sphere-animated",
    "teapot-animated",
    "sponza-animated",
    "glossy",
];

const ROOM: &str = include_str!("builtin/room.toml");
const SPHERE: &str = include_str!("builtin/sphere.toml");
const TEAPOT: &str = include_str!("builtin/teapot.toml");
const SPONZA: &str = include_str!("builtin/sponza.toml");
const SPHERE_ANIMATED: &str = include_str!("builtin/sphere_animated.toml");
const TEAPOT_ANIMATED: &str = include_str!("builtin/teapot_animated.toml");
const SPONZA_ANIMATED: &str = include_str!("builtin/sponza_animated.toml");
const GLOSSY: &str = include_str!("builtin/glossy.toml");

/// Loads the built-in scene `spec` names, or returns `None` if it names none.
/// `sponza:PATH` reads Sponza from PATH (its folder or its `sponza.obj`).
pub fn load(spec: &str) -> Result<Option<Scene>> {
    let in_room = |name: &str, parts: &[&str]| -> Result<Scene> {
        let origin = PathBuf::from(format!("<built-in {name}>"));
        layered(ROOM, parts, &origin)?.build(Path::new("."), &origin, name)
    };
    Ok(Some(match spec {
        "sphere" => in_room("sphere", &[SPHERE])?,
        "teapot" => in_room("teapot", &[TEAPOT])?,
        "sphere-animated" => in_room("sphere-animated", &[SPHERE, SPHERE_ANIMATED])?,
        "teapot-animated" => in_room("teapot-animated", &[TEAPOT, TEAPOT_ANIMATED])?,
        "glossy" => in_room("glossy", &[GLOSSY])?,
        "sponza" => load_sponza(&sponza_dir(None)?, "sponza", &[])?,
        "sponza-animated" => load_sponza(&sponza_dir(None)?, "sponza-animated", &[SPONZA_ANIMATED])?,
        _ => match spec.strip_prefix("sponza:") {
            Some(path) => load_sponza(&sponza_dir(Some(Path::new(path)))?, "sponza", &[])?,
            None => return Ok(None),
        },
    }))
}

/// `base` with each of `parts` merged over it, in order.
fn layered(base: &str, parts: &[&str], origin: &Path) -> Result<description::Description> {
    let mut desc = description::parse(base, origin)?;
    for part in parts {
        desc = desc.merge(description::parse(part, origin)?);
    }
    Ok(desc)
}

fn load_sponza(dir: &Path, name: &str, parts: &[&str]) -> Result<Scene> {
    let origin = dir.join(format!("{name}.toml (built-in)"));
    layered(SPONZA, parts, &origin)?.build(dir, &origin, name)
}

/// Where Crytek Sponza is: an explicit path, else `$SRRT_SCENES/crytek-sponza`, else
/// `../shared/scenes/crytek-sponza` beside the working directory or the source tree.
pub fn sponza_dir(explicit: Option<&Path>) -> Result<PathBuf> {
    let mut candidates: Vec<PathBuf> = Vec::new();
    if let Some(p) = explicit {
        candidates.push(if p.extension().is_some() {
            p.parent().unwrap_or(Path::new(".")).into()
        } else {
            p.into()
        });
    } else {
        if let Some(root) = std::env::var_os("SRRT_SCENES") {
            candidates.push(PathBuf::from(&root).join("crytek-sponza"));
            candidates.push(PathBuf::from(root));
        }
        candidates.push(PathBuf::from("../shared/scenes/crytek-sponza"));
        candidates.push(Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes/crytek-sponza"));
    }
    for c in &candidates {
        if super::files::is_file(&c.join("sponza.obj")) {
            return Ok(c.clone());
        }
    }
    let looked: Vec<String> = candidates
        .iter()
        .map(|c| c.join("sponza.obj").display().to_string())
        .collect();
    bail!(
        "Crytek Sponza not found (looked for {}); set SRRT_SCENES to the folder holding crytek-sponza/, or use --scene sponza:PATH",
        looked.join(", ")
    )
}
