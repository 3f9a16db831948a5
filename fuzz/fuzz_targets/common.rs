//! What every target shares: a folder holding a small valid scene (an OBJ with its MTL and
//! texture, a scene file naming the OBJ), one file of which the fuzzer's bytes replace, and
//! the load of the file a user would name. Any outcome but a panic (or a hang) is fine.

use std::path::Path;

pub const OBJ: &str = "mtllib model.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n\
                       usemtl painted\nf 1/1/1 2/2/1 3/3/1 4/4/1\n";
pub const MTL: &str = "newmtl painted\nKd 1 1 1\nKs 0.5 0.5 0.5\nNs 20\nmap_Kd tex.png\n";
pub const TOML: &str = "[[object]]\nmesh = \"model.obj\"\nscale = 2.0\n[[object]]\nshape = \"sphere\"\nmaterial = \"m\"\n\
                        subdivisions = 4\n[material.m]\ndiffuse = [0.5, 0.5, 0.5]\nreflectivity = 0.5\n";

/// Writes the valid scene into a fresh folder, then `data` as `name`, and loads `entry`.
pub fn load_with(name: &str, data: &[u8], entry: &str) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let write = |n: &str, bytes: &[u8]| std::fs::write(dir.path().join(n), bytes).expect("writable");
    write("model.obj", OBJ.as_bytes());
    write("model.mtl", MTL.as_bytes());
    write("scene.toml", TOML.as_bytes());
    let mut png = Vec::new();
    image::RgbaImage::from_pixel(4, 4, image::Rgba([200, 100, 50, 255]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .expect("a PNG");
    write("tex.png", &png);
    write(name, data);
    let path: &Path = &dir.path().join(entry);
    let _ = srrt::scene::load(path.to_str().expect("a UTF-8 path"));
}
