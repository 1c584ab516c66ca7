# Stress test of the add-on's render-time culling in Solid (Workbench) final renders: many files,
# one session, the camera moved before every render, as the conformance suite does. Run as
#   xvfb-run -a blender -b --factory-startup --python-exit-code 1 --python solid_cameras.py -- \
#       --addon-dir tools/blender --work DIR --rounds N FILE.glb [FILE.glb ...]
# Every file is imported (factory settings, add-on enabled again) `rounds` times and rendered
# from a ring of cameras in turn. Workbench renders are deterministic, so every render from one
# camera of one file must be the same image; a render with fewer outline pixels than the others
# of its camera is a flake (the outline culled for another camera, or not culled at all).
# Exits 1 when one is seen.
import argparse
import hashlib
import math
import os
import struct
import sys
import time
import warnings

import numpy as np

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    for _name, _type in (("bool", bool), ("int", int), ("float", float), ("complex", complex), ("object", object), ("str", str)):
        if _name not in np.__dict__:
            setattr(np, _name, _type)

import addon_utils  # noqa: E402
import bpy  # noqa: E402
from mathutils import Vector  # noqa: E402

ADDON = "celhull_blender"
VIEWS = [(35, 20), (-140, 35), (90, -10), (-60, 60), (170, 5), (-100, -30)]


def fresh(args):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    if args.addon_dir not in sys.path:
        sys.path.insert(0, args.addon_dir)
    assert addon_utils.enable(ADDON, default_set=True, handle_error=None) is not None
    scene = bpy.context.scene
    scene.render.resolution_x = scene.render.resolution_y = args.size
    scene.render.film_transparent = True
    scene.render.filter_size = 0.0
    scene.render.image_settings.file_format = "TARGA_RAW"
    scene.render.image_settings.color_mode = "RGBA"
    scene.view_settings.view_transform = "Standard"
    scene.display.render_aa = "OFF"
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    scene.collection.objects.link(cam)
    scene.camera = cam
    return scene, cam


def cameras(objs):
    pts = [o.matrix_world @ Vector(c) for o in objs if o.type == "MESH" for c in o.bound_box]
    lo = Vector([min(p[i] for p in pts) for i in range(3)])
    hi = Vector([max(p[i] for p in pts) for i in range(3)])
    centre, r = (lo + hi) / 2, max((hi - lo).length / 2, 1e-6)
    dist = r * 1.06 / math.sin(math.radians(15))
    out = []
    for az, el in VIEWS:
        a, e = math.radians(az), math.radians(el)
        d = Vector((math.sin(a) * math.cos(e), -math.cos(a) * math.cos(e), math.sin(e)))
        out.append((centre + d * dist, centre, dist, r))
    return out


def place(cam, view):
    pos, target, dist, r = view
    cam.location = pos
    cam.rotation_mode = "QUATERNION"
    cam.rotation_quaternion = (target - pos).to_track_quat("-Z", "Y")
    cam.data.angle = math.radians(30)
    cam.data.clip_start = max(dist - r * 1.6, dist * 0.02)
    cam.data.clip_end = dist + r * 1.6


def read_tga(path):
    """The RGBA pixels (0..1, top row first) of an uncompressed 32-bit TGA, read from the file
    itself (never through bpy.data.images)."""
    with open(path, "rb") as f:
        data = f.read()
    idlen, cmap, kind = data[0], data[1], data[2]
    w, h, bpp, desc = struct.unpack("<HHBB", data[12:18])
    assert (cmap, kind, bpp) == (0, 2, 32), f"{path}: not an uncompressed 32-bit TGA"
    px = np.frombuffer(data[18 + idlen:18 + idlen + w * h * 4], dtype=np.uint8).reshape(h, w, 4)
    if not desc & 0x20:  # bottom row first
        px = px[::-1]
    return px[..., [2, 1, 0, 3]].astype(np.float32) / 255


PROBE = []


def probe(scene, depsgraph=None):
    """frame_change_post runs inside the render, on the render's own depsgraph: what it evaluated."""
    if depsgraph is None or depsgraph.mode != "RENDER":
        return
    info = []
    for o in scene.objects:
        if o.type != "MESH" or not any(m.type == "NODES" for m in o.modifiers):
            continue
        ev = o.evaluated_get(depsgraph)
        me = ev.to_mesh()
        counts = {}
        mats = me.materials
        for poly in me.polygons:
            m = mats[poly.material_index] if poly.material_index < len(mats) else None
            key = (m.name if m else None, round(m.diffuse_color[3], 2) if m else None)
            counts[key] = counts.get(key, 0) + 1
        slots = [(s.material.name if s.material else None, round(s.material.diffuse_color[3], 2) if s.material else None) for s in ev.material_slots]
        ev.to_mesh_clear()
        info.append((o.name, sorted(counts.items(), key=str), slots))
    cam = scene.camera.evaluated_get(depsgraph)
    PROBE.append((tuple(round(x, 3) for x in cam.matrix_world.translation), info))


def render(scene, path):
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    px = read_tga(path)
    luma = 0.2126 * px[..., 0] + 0.7152 * px[..., 1] + 0.0722 * px[..., 2]
    dark = int(((px[..., 3] > 0.5) & (luma < 0.05)).sum())
    return hashlib.sha1(np.round(px * 255).astype(np.uint8).tobytes()).hexdigest()[:12], dark


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--addon-dir", required=True)
    p.add_argument("--work", required=True)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--size", type=int, default=256)
    p.add_argument("--probe", action="store_true", help="print what each render's own depsgraph evaluated (diagnosis)")
    p.add_argument("files", nargs="+")
    args = p.parse_args(sys.argv[sys.argv.index("--") + 1:])
    os.makedirs(args.work, exist_ok=True)
    if args.probe:
        from bpy.app.handlers import persistent
        bpy.app.handlers.frame_change_post.append(persistent(probe))
    seen = {}  # (file, view) -> [(hash, dark, render number)]
    n = 0
    t0 = time.time()
    for rnd in range(args.rounds):
        for f in args.files:
            scene, cam = fresh(args)
            before = set(bpy.data.objects)
            assert "FINISHED" in bpy.ops.import_scene.gltf(filepath=f)
            views = cameras([o for o in bpy.data.objects if o not in before])
            scene.render.engine = "BLENDER_WORKBENCH"  # (the importer switches Workbench to Eevee)
            scene.frame_set(scene.frame_start)
            # twice round the ring: every camera move is a different one
            for k in list(range(len(views))) + list(range(len(views)))[::-1]:
                place(cam, views[k])
                h, dark = render(scene, os.path.join(args.work, f"{n:04d}-{os.path.basename(f)}-{k}.tga"))
                seen.setdefault((f, k), []).append((h, dark, n))
                # and Solid mode's viewport still draws no shell once the render is done
                for m in bpy.data.materials:
                    if m.get("celhull", {}).get("role") == "outline" and m.diffuse_color[3] != 0.0:
                        raise AssertionError(f"{m.name}: viewport alpha {m.diffuse_color[3]} after a render")
                if args.probe:
                    print(f"PROBE #{n} {os.path.basename(f)} view {k} dark {dark} cam {tuple(round(x, 3) for x in cam.matrix_world.translation)}: {PROBE[-1] if PROBE else None}")
                    PROBE.clear()
                n += 1
    bad = 0
    for (f, k), shots in sorted(seen.items()):
        best = max(s[1] for s in shots)
        for h, d, i in shots:
            if d < 0.8 * best:
                bad += 1
                print(f"FLAKE {os.path.basename(f)} view {k}: render #{i} has {d} outline px, others up to {best}")
        if len({s[0] for s in shots}) > 1:
            print(f"note  {os.path.basename(f)} view {k}: {len({s[0] for s in shots})} different images in {len(shots)} renders: "
                  + ", ".join(f"#{i}:{d}" for _, d, i in shots))
    print(f"solid cameras: {n} renders, {bad} without their outline, {time.time() - t0:.0f} s")
    sys.exit(1 if bad else 0)


main()
