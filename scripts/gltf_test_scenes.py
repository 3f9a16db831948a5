#!/usr/bin/env python3
"""Writes the glTF scenes that scripts/blender-compare.sh renders with srrt and with Blender
(issue 33): `grid.gltf`, red dielectric and gold metal balls of roughness 0.05-0.8 over a
polished grey metal floor (the built-in `glossy` as a glTF file), and `box.gltf`, a red cube like
Khronos' `Box` (metallic and roughness at glTF's defaults) on that floor. Plain Python: no
packages. Usage: gltf_test_scenes.py OUT_DIR"""
import json
import math
import struct
import sys
from pathlib import Path

ROUGHNESS = [0.05, 0.15, 0.3, 0.5, 0.8]


class Writer:
    """One buffer of positions, normals and indices; meshes of one primitive each."""

    def __init__(self):
        self.bin = bytearray()
        self.views, self.accessors, self.meshes, self.nodes = [], [], [], []

    def accessor(self, data, fmt, count, kind, component, extra=None):
        while len(self.bin) % 4:
            self.bin.append(0)
        start = len(self.bin)
        self.bin.extend(b"".join(struct.pack(fmt, *d) for d in data))
        self.views.append({"buffer": 0, "byteOffset": start, "byteLength": len(self.bin) - start})
        a = {"bufferView": len(self.views) - 1, "componentType": component, "count": count, "type": kind}
        a.update(extra or {})
        self.accessors.append(a)
        return len(self.accessors) - 1

    def mesh(self, positions, normals, triangles, material, name):
        lo = [min(p[k] for p in positions) for k in range(3)]
        hi = [max(p[k] for p in positions) for k in range(3)]
        p = self.accessor(positions, "<3f", len(positions), "VEC3", 5126, {"min": lo, "max": hi})
        n = self.accessor(normals, "<3f", len(normals), "VEC3", 5126)
        i = self.accessor(triangles, "<3I", 3 * len(triangles), "SCALAR", 5125)
        self.meshes.append({"name": name, "primitives": [{"attributes": {"POSITION": p, "NORMAL": n}, "indices": i, "material": material}]})
        self.nodes.append({"mesh": len(self.meshes) - 1, "name": name})


def sphere(centre, radius, rings=24, segments=48):
    positions, normals, triangles = [], [], []
    for r in range(rings + 1):
        theta = math.pi * r / rings
        for s in range(segments + 1):
            phi = 2 * math.pi * s / segments
            n = (math.sin(theta) * math.cos(phi), math.cos(theta), math.sin(theta) * math.sin(phi))
            normals.append(n)
            positions.append(tuple(centre[k] + radius * n[k] for k in range(3)))
    for r in range(rings):
        for s in range(segments):
            a, b = r * (segments + 1) + s, (r + 1) * (segments + 1) + s
            triangles += [(a, a + 1, b), (a + 1, b + 1, b)]
    return positions, normals, triangles


def cube(centre, size):
    positions, normals, triangles = [], [], []
    for axis in range(3):
        for sign in (-1, 1):
            n = [0.0, 0.0, 0.0]
            n[axis] = sign
            u, v = [0.0] * 3, [0.0] * 3
            u[(axis + 1) % 3], v[(axis + 2) % 3] = 1.0, 1.0
            base = len(positions)
            corners = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
            for a, b in corners if sign > 0 else corners[::-1]:
                positions.append(tuple(centre[k] + 0.5 * size * (n[k] + a * u[k] + b * v[k]) for k in range(3)))
                normals.append(tuple(n))
            triangles += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return positions, normals, triangles


def floor(w, size=8.0):
    h = size / 2
    positions = [(-h, 0.0, -h), (-h, 0.0, h), (h, 0.0, h), (h, 0.0, -h)]
    w.mesh(positions, [(0.0, 1.0, 0.0)] * 4, [(0, 1, 2), (0, 2, 3)], 0, "floor")


def material(name, base, metallic, roughness):
    return {"name": name, "pbrMetallicRoughness": {"baseColorFactor": [*base, 1.0], "metallicFactor": metallic, "roughnessFactor": roughness}}


def look_at(eye, target):
    """A glTF camera node's rotation (it looks down its −Z with +Y up) from eye to target."""
    f = [target[k] - eye[k] for k in range(3)]
    yaw = math.atan2(-f[0], -f[2])
    pitch = math.atan2(f[1], math.hypot(f[0], f[2]))
    qy = (0.0, math.sin(yaw / 2), 0.0, math.cos(yaw / 2))
    qx = (math.sin(pitch / 2), 0.0, 0.0, math.cos(pitch / 2))
    x1, y1, z1, w1 = qy
    x2, y2, z2, w2 = qx
    return [w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2]


def write(path, w, materials, eye, target, light):
    w.nodes.append({"camera": 0, "translation": eye, "rotation": look_at(eye, target), "name": "camera"})
    w.nodes.append({"extensions": {"KHR_lights_punctual": {"light": 0}}, "translation": light, "name": "light"})
    doc = {
        "asset": {"version": "2.0", "generator": "srrt scripts/gltf_test_scenes.py"},
        "scene": 0,
        "scenes": [{"nodes": list(range(len(w.nodes)))}],
        "nodes": w.nodes,
        "meshes": w.meshes,
        "materials": materials,
        "cameras": [{"type": "perspective", "perspective": {"yfov": math.radians(45.0), "znear": 0.05, "aspectRatio": 16 / 9}}],
        "extensionsUsed": ["KHR_lights_punctual"],
        # Far enough (5 m and more) that srrt's falloff 1/(1 + d²) is the inverse-square law.
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 120.0}]}},
        "buffers": [{"uri": path.stem + ".bin", "byteLength": len(w.bin)}],
        "bufferViews": w.views,
        "accessors": w.accessors,
    }
    path.with_suffix(".bin").write_bytes(bytes(w.bin))
    path.write_text(json.dumps(doc, indent=1))


def main(out):
    out.mkdir(parents=True, exist_ok=True)
    floor_material = material("floor", (0.6, 0.6, 0.6), 1.0, 0.02)
    # The grid: front row dielectric, back row metal.
    w = Writer()
    floor(w)
    materials = [floor_material]
    for row, (kind, base, metallic, z) in enumerate([("dielectric", (0.8, 0.1, 0.08), 0.0, 1.4), ("metal", (1.0, 0.77, 0.34), 1.0, -0.9)]):
        for i, r in enumerate(ROUGHNESS):
            materials.append(material(f"{kind} {r}", base, metallic, r))
            p, n, t = sphere((-3.2 + 1.6 * i, 0.5, z), 0.5)
            w.mesh(p, n, t, len(materials) - 1, f"{kind} ball {r}")
    write(out / "grid.gltf", w, materials, [0.0, 4.8, 6.2], [0.0, 0.2, -0.2], [3.0, 6.0, 5.0])
    # The box: glTF's default material (metallic 1, roughness 1) in red.
    w = Writer()
    floor(w)
    p, n, t = cube((0.0, 0.5, 0.0), 1.0)
    w.mesh(p, n, t, 1, "box")
    box = {"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.0, 0.0, 1.0]}}
    write(out / "box.gltf", w, [floor_material, box], [1.5, 1.8, 4.0], [0.0, 0.5, 0.0], [3.0, 6.0, 5.0])


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(Path(sys.argv[1]))
