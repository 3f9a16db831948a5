"""Renders a glTF file with Blender Cycles, limited to what srrt computes: direct light from
point lights without shadows, an unoccluded ambient term, one specular bounce, no diffuse
interreflection; the lights calibrated to srrt's units. Run by scripts/blender-compare.sh:
blender -b --python blender_render.py -- GLTF OUT.png WIDTH HEIGHT SAMPLES AMBIENT BACKGROUND
(AMBIENT, BACKGROUND: r,g,b: srrt's world for the file)."""
import math
import sys

import bpy
import numpy as np

np.bool = bool  # Debian 12's numpy 1.24 under Blender 3.4's glTF importer
argv = sys.argv[sys.argv.index("--") + 1:]
src, out, w, h, spp = argv[0], argv[1], int(argv[2]), int(argv[3]), int(argv[4])
ambient = [float(v) for v in argv[5].split(",")]
background = [float(v) for v in argv[6].split(",")]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=src)
sc = bpy.context.scene
sc.render.engine = 'CYCLES'
sc.cycles.device = 'CPU'
sc.cycles.samples = spp
sc.cycles.use_denoising = False
sc.render.resolution_x, sc.render.resolution_y = w, h
sc.render.resolution_percentage = 100
sc.view_settings.view_transform = 'Standard'
sc.view_settings.look = 'None'
sc.cycles.max_bounces = 8
sc.cycles.diffuse_bounces = 0
sc.cycles.transmission_bounces = 0
sc.cycles.volume_bounces = 0
sc.cycles.transparent_max_bounces = 0
sc.cycles.glossy_bounces = 1
sc.cycles.filter_width = 0.01  # the pixel centre, as srrt
sc.camera = [o for o in sc.objects if o.type == 'CAMERA'][0]
for o in sc.objects:
    if o.type == 'LIGHT':
        # glTF candela J became J·4π/683 W; srrt's point light of intensity J lights a white
        # Lambert surface at distance d (≫ 1 m) to J/d²: Cycles' to P/(4π² d²).
        o.data.energy = o.data.energy * 683.0 / (4 * math.pi) * 4 * math.pi ** 2
        o.data.shadow_soft_size = 0.0
    if o.type == 'MESH':
        o.visible_shadow = False
# The world: srrt's background where rays see it (camera, glossy), its ambient for diffuse.
world = bpy.data.worlds.new("srrt")
sc.world = world
world.use_nodes = True
nt = world.node_tree
nt.nodes.clear()
path = nt.nodes.new('ShaderNodeLightPath')
amb = nt.nodes.new('ShaderNodeBackground'); amb.inputs[0].default_value = (*ambient, 1)
bg = nt.nodes.new('ShaderNodeBackground'); bg.inputs[0].default_value = (*background, 1)
mix = nt.nodes.new('ShaderNodeMixShader')
outn = nt.nodes.new('ShaderNodeOutputWorld')
nt.links.new(path.outputs['Is Diffuse Ray'], mix.inputs[0])
nt.links.new(bg.outputs[0], mix.inputs[1])
nt.links.new(amb.outputs[0], mix.inputs[2])
nt.links.new(mix.outputs[0], outn.inputs[0])
sc.render.filepath = out
bpy.ops.render.render(write_still=True)
