# Blender (Eevee) side of the celhull conformance suite. Run by lib/blender.mjs as
#   blender -b --factory-startup --python-exit-code 1 --python render.py -- JOBS.json
# JOBS.json: {"size": N, "jobs": [{"file": ..., "out": PREFIX, "size": N (optional, the job's own), "cams": [{position, target, fov, near, far}]}]}
# For each job it imports the glTF/GLB with Blender's own importer (which turns doubleSided: false
# into per-material backface culling), renders every camera with Eevee on a transparent film and
# writes PREFIX-<i>.png (RGBA; the suite composites the backgrounds itself).
# Fixes for the known problems (see shared/docs/gltf-and-viewers.md):
#  - Debian's Blender 3.4 importer uses np.bool & co., removed in numpy 1.24: restored before import.
#  - Eevee, not Workbench (global culling only) or Cycles (ignores culling).
#  - the hull would cast shadows on the model near the terminator in Eevee: no light here casts
#    shadows (world light plus a shadowless sun), and outline materials get no shadow either.
#  - Blender exits 0 on script errors: run with --python-exit-code 1, and errors are re-raised.
import json
import math
import sys
import traceback
import warnings

import numpy as np

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    for _name, _type in (("bool", bool), ("int", int), ("float", float), ("complex", complex), ("object", object), ("str", str)):
        try:
            getattr(np, _name)
        except AttributeError:
            setattr(np, _name, _type)

import bpy  # noqa: E402
from mathutils import Vector  # noqa: E402


def to_blender(v):
    # glTF is Y-up, Blender Z-up; the importer maps (x, y, z) to (x, -z, y).
    return Vector((v[0], -v[2], v[1]))


def set_engine(scene):
    for engine in ("BLENDER_EEVEE", "BLENDER_EEVEE_NEXT"):
        try:
            scene.render.engine = engine
            return engine
        except TypeError:
            continue
    raise RuntimeError("no Eevee engine in this Blender")


def setup_scene(size):
    scene = bpy.context.scene
    engine = set_engine(scene)
    scene.render.resolution_x = size
    scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = True
    scene.render.filter_size = 0.0
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"
    scene.render.image_settings.color_depth = "8"
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    ee = scene.eevee
    for attr, value in (("taa_render_samples", 1), ("use_gtao", False), ("use_bloom", False),
                        ("use_ssr", False), ("use_soft_shadows", False), ("use_shadows", False)):
        if hasattr(ee, attr):
            try:
                setattr(ee, attr, value)
            except (AttributeError, TypeError):
                pass
    world = bpy.data.worlds.new("conformance") if scene.world is None else scene.world
    scene.world = world
    world.use_nodes = True
    bg = world.node_tree.nodes.get("Background")
    bg.inputs[0].default_value = (0.8, 0.8, 0.8, 1.0)
    bg.inputs[1].default_value = 1.0
    sun_data = bpy.data.lights.new("conformance-sun", type="SUN")
    sun_data.energy = 2.0
    sun_data.use_shadow = False
    sun = bpy.data.objects.new("conformance-sun", sun_data)
    sun.rotation_euler = (math.radians(40), 0, math.radians(30))
    scene.collection.objects.link(sun)
    cam_data = bpy.data.cameras.new("conformance-camera")
    cam = bpy.data.objects.new("conformance-camera", cam_data)
    scene.collection.objects.link(cam)
    scene.camera = cam
    return engine, cam


def no_outline_shadows():
    for mat in bpy.data.materials:
        name = (mat.name or "").lower()
        if "outline" in name or "celhull" in name:
            if hasattr(mat, "shadow_method"):
                mat.shadow_method = "NONE"
            if hasattr(mat, "use_backface_culling_shadow"):
                mat.use_backface_culling_shadow = True


def hide_nodes(names):
    # the same nodes the browser viewers take out, with their children
    doomed = set()

    def walk(o):
        doomed.add(o)
        for c in o.children:
            walk(c)

    for o in list(bpy.context.scene.objects):
        if o.name in names:
            walk(o)
    for o in doomed:
        bpy.data.objects.remove(o, do_unlink=True)


def place_camera(cam, c):
    pos = to_blender(c["position"])
    target = to_blender(c["target"])
    cam.location = pos
    cam.rotation_mode = "QUATERNION"
    cam.rotation_quaternion = (target - pos).to_track_quat("-Z", "Y")
    cam.data.sensor_fit = "VERTICAL"
    cam.data.lens_unit = "FOV"
    cam.data.angle_y = math.radians(c["fov"])
    cam.data.clip_start = c["near"]
    cam.data.clip_end = c["far"]


def main():
    argv = sys.argv[sys.argv.index("--") + 1:]
    with open(argv[0]) as f:
        spec = json.load(f)
    results = []
    for job in spec["jobs"]:
        try:
            bpy.ops.wm.read_factory_settings(use_empty=True)
            engine, cam = setup_scene(job.get("size") or spec["size"])
            bpy.ops.import_scene.gltf(filepath=job["file"])
            hide_nodes(job.get("hide") or [])
            no_outline_shadows()
            bpy.context.scene.frame_set(bpy.context.scene.frame_start)
            for i, c in enumerate(job["cams"]):
                place_camera(cam, c)
                bpy.context.scene.render.filepath = f'{job["out"]}-{i}.png'
                bpy.ops.render.render(write_still=True)
            results.append({"file": job["file"], "ok": True, "engine": engine})
        except Exception as e:  # one bad file must not hide the others; reported per job
            traceback.print_exc()
            results.append({"file": job["file"], "ok": False, "error": f"{type(e).__name__}: {e}"})
    with open(argv[1], "w") as f:
        json.dump({"blender": bpy.app.version_string, "results": results}, f)


try:
    main()
except Exception:
    traceback.print_exc()
    raise
