# Blender side of the celhull conformance suite. Run by lib/blender.mjs as
#   blender -b --factory-startup --python-exit-code 1 --python render.py -- JOBS.json RESULTS.json
# JOBS.json: {"size": N, "addon_dir": DIR, "configs": [{"name", "engine", "addon"}],
#             "jobs": [{"file", "out": PREFIX, "size" (optional), "hide": [node names],
#                       "cams": [{position, target, fov, near, far}], "configs": [names] (optional)}]}
# Every job is imported with Blender's own glTF importer and rendered from every camera in each
# of its configs on a transparent film, as PREFIX-<config>-<i>.png (RGBA; the suite composites
# the backgrounds itself). Configs:
#  - addon false (blender-plain): a plain import, Eevee (the only engine that shows an inverted
#    hull without help), no light casting shadows, outline materials casting none;
#  - addon true: the celhull add-on (tools/blender/celhull_blender) enabled first, so that
#    File > Import > glTF 2.0 sets the outlines up through its importer hook; then Workbench
#    (Solid), Eevee with a shadow-casting sun, or Cycles lit by a sun near the camera (every
#    visible point sends a shadow ray out through the hull, which must let it pass), one
#    sample at the pixel centre, direct light from that sun only and a fixed seed: no noise.
# Fixes for the known problems (see shared/docs/gltf-and-viewers.md):
#  - Debian's Blender 3.4 importer uses np.bool & co., removed in numpy 1.24: restored before the
#    first import here (plain runs; the add-on does it itself).
#  - Blender exits 0 on script errors: run with --python-exit-code 1, and errors are re-raised.
import json
import math
import os
import sys
import time
import traceback
import warnings

import numpy as np

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    for _name, _type in (("bool", bool), ("int", int), ("float", float), ("complex", complex), ("object", object), ("str", str)):
        if _name not in np.__dict__:
            setattr(np, _name, _type)

import addon_utils  # noqa: E402
import bpy  # noqa: E402
from mathutils import Euler, Vector  # noqa: E402

ADDON = "celhull_blender"


def to_blender(v):
    # glTF is Y-up, Blender Z-up; the importer maps (x, y, z) to (x, -z, y).
    return Vector((v[0], -v[2], v[1]))


def set_engine(scene, kind):
    names = {"EEVEE": ("BLENDER_EEVEE", "BLENDER_EEVEE_NEXT"), "WORKBENCH": ("BLENDER_WORKBENCH",), "CYCLES": ("CYCLES",)}[kind]
    for engine in names:
        try:
            scene.render.engine = engine
            return engine
        except TypeError:
            continue
    raise RuntimeError(f"no {kind} engine in this Blender")


def try_set(obj, **values):
    for attr, value in values.items():
        if hasattr(obj, attr):
            try:
                setattr(obj, attr, value)
            except (AttributeError, TypeError):
                pass


def setup_scene(size):
    scene = bpy.context.scene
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
    try_set(scene.eevee, taa_render_samples=1, use_gtao=False, use_bloom=False, use_ssr=False, use_soft_shadows=False, use_shadows=False)
    # Eevee renders the world's light probe again for every image: at the default 512 px that is
    # over a second per image on a CPU driver; a constant grey world loses nothing at 64 px.
    try_set(scene.eevee, gi_cubemap_resolution="64", gi_visibility_resolution="8", gi_diffuse_bounces=0)
    # Workbench: the defaults of a new scene (studio light, material colour), no anti-aliasing
    try_set(scene.display, render_aa="OFF")
    cy = scene.cycles
    # Cycles: one sample at the pixel centre, direct light only, a fixed seed (and, below, no
    # emissive surface sampled as a light): a render with no noise, as sharp as the others
    try_set(cy, samples=1, preview_samples=1, use_denoising=False, use_adaptive_sampling=False, seed=0, device="CPU",
            pixel_filter_type="BOX", filter_width=0.01, max_bounces=0, diffuse_bounces=0, glossy_bounces=0,
            transmission_bounces=0, volume_bounces=0, transparent_max_bounces=16, caustics_reflective=False,
            caustics_refractive=False, use_light_tree=False)
    world = bpy.data.worlds.new("conformance") if scene.world is None else scene.world
    scene.world = world
    world.use_nodes = True
    sun_data = bpy.data.lights.new("conformance-sun", type="SUN")
    sun = bpy.data.objects.new("conformance-sun", sun_data)
    scene.collection.objects.link(sun)
    cam_data = bpy.data.cameras.new("conformance-camera")
    cam = bpy.data.objects.new("conformance-camera", cam_data)
    scene.collection.objects.link(cam)
    scene.camera = cam
    return cam, sun


def light_for(config, scene, sun):
    """Per config: the world light and the sun."""
    bg = scene.world.node_tree.nodes.get("Background")
    bg.inputs[0].default_value = (0.8, 0.8, 0.8, 1.0)
    kind = config["engine"]
    bg.inputs[1].default_value = 0.0 if kind == "CYCLES" else 1.0
    sun.data.energy = 2.5 if kind == "CYCLES" else 2.0
    sun.data.angle = 0.0
    # Plain Eevee: nothing casts shadows (the hull would shade the model near the terminator).
    # With the add-on the hull must cast none itself, so the sun casts them.
    sun.data.use_shadow = bool(config["addon"])
    sun.rotation_mode = "XYZ"
    sun.rotation_euler = (math.radians(40), 0, math.radians(30))
    if kind == "CYCLES":
        # Emissive surfaces (PalmTree's water) would be lights too, picked at random against the
        # sun: noise, and a different pattern once the hull's transparent hits use up random
        # numbers (36% of the water changed). The sun alone lights the scene.
        for mat in bpy.data.materials:
            try_set(mat.cycles, sample_as_light=False, emission_sampling="NONE")


def headlight(sun, cam):
    # a sun from just above and left of the camera: every surface the camera sees is lit, and
    # sends its shadow ray out through its own hull
    sun.rotation_mode = "QUATERNION"
    sun.rotation_quaternion = cam.rotation_quaternion @ Euler((math.radians(12), math.radians(-18), 0)).to_quaternion()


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


def enable_addon(addon_dir):
    if addon_dir not in sys.path:
        sys.path.insert(0, addon_dir)
    mod = addon_utils.enable(ADDON, default_set=True, handle_error=None)
    if mod is None or ADDON not in bpy.context.preferences.addons:
        raise RuntimeError(f"could not enable the {ADDON} add-on from {addon_dir}")
    return mod


def run_job(job, configs, spec, timings):
    # A fresh file for every job; the factory settings also reset the add-ons, so it is enabled
    # again when the configs need it (before the import, whose hook sets the outlines up).
    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon = configs[0]["addon"]
    if addon:
        enable_addon(spec["addon_dir"])
    scene = bpy.context.scene
    cam, sun = setup_scene(job.get("size") or spec["size"])
    t = time.time()
    bpy.ops.import_scene.gltf(filepath=job["file"])
    timings["import"] = timings.get("import", 0) + time.time() - t
    hide_nodes(job.get("hide") or [])
    if not addon:
        no_outline_shadows()
    scene.frame_set(scene.frame_start)
    for config in configs:
        t = time.time()
        set_engine(scene, config["engine"])
        light_for(config, scene, sun)
        for i, c in enumerate(job["cams"]):
            place_camera(cam, c)
            if config["engine"] == "CYCLES":
                headlight(sun, cam)
            # the moved camera's matrix, up to date before the render reads it (the add-on's
            # render-time culling looks at it through Geometry Nodes)
            bpy.context.view_layer.update()
            scene.render.filepath = f'{job["out"]}-{config["name"]}-{i}.png'
            bpy.ops.render.render(write_still=True)
        timings[config["name"]] = timings.get(config["name"], 0) + time.time() - t


def main():
    argv = sys.argv[sys.argv.index("--") + 1:]
    with open(argv[0]) as f:
        spec = json.load(f)
    configs = {c["name"]: c for c in spec["configs"]}
    results = []
    timings = {}
    # plain imports first, then with the add-on (enabled per file, as a user's session has it)
    for addon in (False, True):
        for job in spec["jobs"]:
            mine = [configs[n] for n in job.get("configs", list(configs)) if configs[n]["addon"] == addon]
            if not mine:
                continue
            try:
                run_job(job, mine, spec, timings)
                results.append({"file": job["file"], "out": job["out"], "configs": [c["name"] for c in mine], "ok": True})
            except Exception as e:  # one bad file must not hide the others; reported per job
                traceback.print_exc()
                results.append({"file": job["file"], "out": job["out"], "configs": [c["name"] for c in mine], "ok": False, "error": f"{type(e).__name__}: {e}"})
    with open(argv[1], "w") as f:
        json.dump({"blender": bpy.app.version_string, "results": results, "seconds": timings}, f)


try:
    main()
except Exception:
    traceback.print_exc()
    raise
