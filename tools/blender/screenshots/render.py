# The README's before-and-after renders of the baked sample knot in Blender:
#   target/debug/celhull bake assets/knot.glb -o target/knot.outlined.glb
#   xvfb-run -a blender -b --factory-startup --python-exit-code 1 \
#       --python tools/blender/screenshots/render.py -- target/knot.outlined.glb tools/blender/screenshots
# "before": a plain File > Import > glTF 2.0 (numpy's aliases restored by hand, as the add-on
# would); "after": the same with the celhull add-on enabled (from tools/blender). Each in Solid
# (Workbench), Eevee and Cycles, as <engine>-before.png and <engine>-after.png; the committed
# copies are reduced to 256 colours: convert F -colors 256 PNG8:F.
import math
import os
import sys

import numpy as np

for _name, _type in (("bool", bool), ("int", int), ("float", float), ("complex", complex), ("object", object), ("str", str)):
    if _name not in np.__dict__:
        setattr(np, _name, _type)

import addon_utils  # noqa: E402
import bpy  # noqa: E402
from mathutils import Vector  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ENGINES = (("solid", "BLENDER_WORKBENCH"), ("eevee", "BLENDER_EEVEE"), ("cycles", "CYCLES"))


def scene_for(path, addon):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    if addon:
        sys.path.insert(0, os.path.dirname(HERE))
        assert addon_utils.enable("celhull_blender", default_set=True) is not None
    scene = bpy.context.scene
    bpy.ops.import_scene.gltf(filepath=path)
    pts = [o.matrix_world @ Vector(c) for o in scene.objects if o.type == "MESH" for c in o.bound_box]
    lo = Vector([min(p[i] for p in pts) for i in range(3)])
    hi = Vector([max(p[i] for p in pts) for i in range(3)])
    centre, radius = (lo + hi) / 2, (hi - lo).length / 2
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    scene.collection.objects.link(cam)
    scene.camera = cam
    cam.data.angle = math.radians(30)
    cam.location = centre + Vector((0.55, -1.0, 0.45)).normalized() * radius * 3.3
    cam.rotation_mode = "QUATERNION"
    cam.rotation_quaternion = (centre - cam.location).to_track_quat("-Z", "Y")
    if addon:  # the camera came after the import: what a render does before it starts
        import celhull_blender

        celhull_blender.outline.point_at_camera(scene)
    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    sun.data.energy = 3.0
    sun.data.angle = math.radians(2)
    sun.rotation_euler = (math.radians(50), math.radians(15), math.radians(-40))
    scene.collection.objects.link(sun)
    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs[0].default_value = (0.45, 0.47, 0.52, 1)
    scene.world = world
    scene.render.resolution_x, scene.render.resolution_y = 320, 240
    scene.render.film_transparent = False
    scene.view_settings.view_transform = "Standard"
    scene.eevee.taa_render_samples = 16
    scene.eevee.use_soft_shadows = False
    scene.eevee.gi_cubemap_resolution = "128"
    scene.cycles.samples = 48
    scene.cycles.use_denoising = False
    scene.cycles.max_bounces = 4
    return scene


def main():
    src, out = sys.argv[sys.argv.index("--") + 1:][:2]
    os.makedirs(out, exist_ok=True)
    for addon, tag in ((False, "before"), (True, "after")):
        scene = scene_for(src, addon)
        for name, engine in ENGINES:
            scene.render.engine = engine
            scene.render.filepath = os.path.join(out, f"{name}-{tag}.png")
            bpy.ops.render.render(write_still=True)


main()
