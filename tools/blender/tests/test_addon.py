# Headless tests of the celhull Blender add-on. Run by tools/blender/tests/run.sh as
#   BLENDER_USER_SCRIPTS=TMP xvfb-run -a blender -b --factory-startup --python-exit-code 1 \
#       --python test_addon.py -- --zip ADDON.zip --celhull BIN --knot KNOT.glb --work DIR
# It installs the zip as a user would (Preferences > Add-ons > Install), enables it, imports
# files baked by the real celhull binary with File > Import > glTF 2.0 (bpy.ops.import_scene.gltf)
# and checks the renders' pixels in Workbench, Eevee and Cycles, the panel's operators and the
# re-bake (in process with the celhull Python package from --celhull-python DIR, and with the
# binary). Exits non-zero when a test fails.
import argparse
import math
import os
import struct
import subprocess
import sys
import time
import traceback

import numpy as np

# Before anything imports io_scene_gltf2: whether this numpy lacks the aliases the add-on restores.
NUMPY_LACKS_BOOL = "bool" not in np.__dict__

import addon_utils  # noqa: E402
import bpy  # noqa: E402
from mathutils import Vector  # noqa: E402

ADDON = "celhull_blender"
ARGS = None
TESTS = []
SIZE = 96


def test(fn):
    TESTS.append(fn)
    return fn


# ------------------------------------------------------------------ helpers
def bake(src, dst, *flags):
    r = subprocess.run([ARGS.celhull, "bake", src, "-o", dst, "-q", *flags], capture_output=True, text=True)
    assert r.returncode == 0, f"celhull bake failed: {r.stderr}"
    return dst


def files():
    """The knot baked both ways (made once)."""
    if not hasattr(files, "cache"):
        prim = bake(ARGS.knot, os.path.join(ARGS.work, "knot.primitive.glb"), "--width-frac", "0.015")
        mesh = bake(ARGS.knot, os.path.join(ARGS.work, "knot.mesh.glb"), "--width-frac", "0.015", "--hull-as", "mesh")
        files.cache = {"plain": ARGS.knot, "primitive": prim, "mesh": mesh}
    return files.cache


def addon():
    import celhull_blender

    return celhull_blender


def fresh(setup_on_import=True):
    """An empty file with the add-on enabled (factory settings reset the add-ons)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    mod = addon_utils.enable(ADDON, default_set=True, handle_error=None)
    assert mod is not None, "the add-on did not enable"
    prefs = bpy.context.preferences.addons[ADDON].preferences
    prefs.celhull_path = ARGS.celhull
    prefs.setup_on_import = setup_on_import
    scene = bpy.context.scene
    scene.render.resolution_x = scene.render.resolution_y = SIZE
    scene.render.film_transparent = True
    scene.render.filter_size = 0.0
    scene.view_settings.view_transform = "Standard"
    scene.display.render_aa = "OFF"
    ee = scene.eevee
    ee.taa_render_samples = 1
    for attr, value in (("gi_cubemap_resolution", "64"), ("gi_visibility_resolution", "8"), ("use_soft_shadows", False)):
        if hasattr(ee, attr):
            setattr(ee, attr, value)
    cy = scene.cycles
    cy.samples = 1
    cy.use_denoising = False
    cy.use_adaptive_sampling = False
    cy.pixel_filter_type = "BOX"
    cy.filter_width = 0.01
    cy.max_bounces = 0
    world = bpy.data.worlds.new("test")
    scene.world = world
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs[0].default_value = (0.8, 0.8, 0.8, 1)
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    scene.collection.objects.link(cam)
    scene.camera = cam
    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    sun.data.energy = 2.0
    sun.data.angle = 0.0
    sun.rotation_euler = (math.radians(40), 0, math.radians(30))
    scene.collection.objects.link(sun)
    return scene


def import_gltf(path):
    before = set(bpy.data.objects)
    assert "FINISHED" in bpy.ops.import_scene.gltf(filepath=path)
    return [o for o in bpy.data.objects if o not in before]


def body_points(only=None):
    """World positions of the vertices of every face that is not a hull (of the given objects)."""
    out = addon().outline
    pts = []
    for o in only or bpy.context.scene.objects:
        if o.type != "MESH" or out.is_hull_object(o):
            continue
        mats = o.data.materials
        used = set()
        for p in o.data.polygons:
            m = mats[p.material_index] if p.material_index < len(mats) else None
            if not out.is_outline_material(m):
                used.update(p.vertices)
        pts += [o.matrix_world @ o.data.vertices[i].co for i in used]
    return pts


def frame(direction=(0.55, -1.0, 0.45), only=None):
    """Points the camera at the bodies (never the hulls: the same view with and without them)."""
    pts = body_points(only)
    lo = Vector([min(p[i] for p in pts) for i in range(3)])
    hi = Vector([max(p[i] for p in pts) for i in range(3)])
    centre = (lo + hi) / 2
    radius = (hi - lo).length / 2
    cam = bpy.context.scene.camera
    cam.data.angle = math.radians(30)
    cam.location = centre + Vector(direction).normalized() * radius * 4.2
    cam.rotation_mode = "QUATERNION"
    cam.rotation_quaternion = (centre - cam.location).to_track_quat("-Z", "Y")
    cam.data.clip_start = radius * 0.05
    cam.data.clip_end = radius * 20


def render(engine, name, world_light=None):
    """Renders the scene with an engine; returns its RGBA pixels (H, W, 4), top row first.
    Cycles is lit by the sun alone unless world_light is given (the world would be a light
    sampled at random: noise at one sample)."""
    scene = bpy.context.scene
    scene.render.engine = {"EEVEE": "BLENDER_EEVEE", "WORKBENCH": "BLENDER_WORKBENCH", "CYCLES": "CYCLES"}[engine]
    strength = scene.world.node_tree.nodes["Background"].inputs[1]
    if world_light is None:
        world_light = 0.0 if engine == "CYCLES" else 1.0
    strength.default_value = world_light
    path = os.path.join(ARGS.work, f"{name}-{engine.lower()}.png")
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    img = bpy.data.images.load(path, check_existing=False)
    px = np.array(img.pixels[:], dtype=np.float32).reshape(img.size[1], img.size[0], 4)[::-1]
    bpy.data.images.remove(img)
    return px


def outline_measures(orig, baked):
    """coverage: dark share of the ring just outside the original's silhouette; changed: share
    of the silhouette whose colour changed by more than 40/255 (inner contour lines included)."""
    mask = orig[..., 3] > 0.5
    grown = mask.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            grown |= np.roll(np.roll(mask, dy, 0), dx, 1)
    ring = grown & ~mask
    luma = 0.2126 * baked[..., 0] + 0.7152 * baked[..., 1] + 0.0722 * baked[..., 2]
    dark = (baked[..., 3] > 0.5) & (luma < 0.25)
    coverage = float(dark[ring].mean()) if ring.any() else 0.0
    diff = np.abs(baked[..., :3] * baked[..., 3:] - orig[..., :3] * orig[..., 3:]).max(axis=2) > 40 / 255
    changed = float(diff[mask].mean()) if mask.any() else 0.0
    return coverage, changed, int(mask.sum())


def original_renders(engines, direction=(0.55, -1.0, 0.45)):
    """The unbaked knot's renders (the reference), keyed by engine."""
    key = (tuple(engines), direction)
    cache = original_renders.__dict__.setdefault("cache", {})
    if key not in cache:
        fresh()
        import_gltf(files()["plain"])
        frame(direction)
        cache[key] = {e: render(e, f"original-{e}") for e in engines}
    return cache[key]


def assert_outline(orig, baked, what, max_changed=0.15):
    cov, changed, n = outline_measures(orig, baked)
    assert n > 500, f"{what}: the model covers only {n} px"
    assert cov >= 0.9, f"{what}: outline coverage {cov:.3f} < 0.9"
    assert changed <= max_changed, f"{what}: {changed:.1%} of the model changed (a shell over it?)"
    return cov, changed


def assert_no_outline(orig, baked, what):
    cov, changed, _ = outline_measures(orig, baked)
    assert cov < 0.2, f"{what}: an outline shows (coverage {cov:.3f})"
    assert changed < 0.01, f"{what}: {changed:.1%} of the model changed"


def outline_mods(obj):
    return addon().outline.outline_modifiers(obj)


# ------------------------------------------------------------------ tests
@test
def enabling_restores_numpy_aliases_and_registers():
    # the runner enabled the add-on once before the tests: np.bool & co. must be back
    assert "bool" in np.__dict__ and np.bool is bool, "np.bool not restored"
    assert NUMPY_LACKS_BOOL or np.__version__ < "1.24", "this numpy had np.bool before: the check proves nothing here"
    info = addon().bl_info
    assert info["blender"] <= bpy.app.version, info
    assert hasattr(bpy.types, "CELHULL_PT_sidebar") and hasattr(bpy.types.Scene, "celhull")
    assert addon()._before_render in bpy.app.handlers.render_pre
    assert addon()._after_render in bpy.app.handlers.render_post and addon()._after_render in bpy.app.handlers.render_cancel


@test
def import_sets_up_primitive_hulls():
    fresh()
    objs = import_gltf(files()["primitive"])
    knot = next(o for o in objs if o.type == "MESH")
    out = addon().outline
    mats = out.outline_materials_of(knot)
    assert len(mats) == 1, mats
    mat = mats[0]
    assert out.role(mat) == "outline"
    assert mat.use_backface_culling, "Eevee's culling must stay on"
    assert tuple(mat.diffuse_color)[3] == 0.0, "Solid mode would draw the shell"
    if hasattr(mat, "shadow_method"):
        assert mat.shadow_method == "NONE"
    mods = outline_mods(knot)
    assert len(mods) == 1 and mods[0] == knot.modifiers[-1], [m.name for m in knot.modifiers]
    ids = dict(addon().compat.group_inputs(mods[0].node_group))
    twin = mods[0][ids["Render outline"]]
    assert twin is not None and tuple(twin.diffuse_color)[3] == 1.0 and twin.use_backface_culling
    assert mods[0][ids["Camera"]] == bpy.context.scene.camera
    assert mods[0][ids["Hidden"]].name == out.HIDDEN_NAME
    # the body's own material is untouched
    body = [s.material for s in knot.material_slots if not out.is_outline_material(s.material)][0]
    assert tuple(body.diffuse_color)[3] == 1.0 and body.get(out.PROP) is None


@test
def import_sets_up_hull_objects():
    fresh()
    objs = import_gltf(files()["mesh"])
    out = addon().outline
    hulls = [o for o in objs if out.is_hull_object(o)]
    bodies = [o for o in objs if o.type == "MESH" and o not in hulls]
    assert len(hulls) == 1 and len(bodies) == 1, (hulls, bodies)
    h = hulls[0]
    assert h.parent == bodies[0]
    assert h.visible_camera and not h.visible_shadow and not h.visible_diffuse and not h.visible_glossy
    assert not h.display.show_shadows and h.color[3] == 0.0
    assert len(outline_mods(h)) == 1 and not outline_mods(bodies[0])


@test
def outlines_render_in_every_engine():
    engines = ["WORKBENCH", "EEVEE", "CYCLES"]
    ref = original_renders(engines)
    figures = []
    for kind in ("primitive", "mesh"):
        fresh()
        import_gltf(files()[kind])
        frame()
        for e in engines:
            cov, changed = assert_outline(ref[e], render(e, f"{kind}"), f"{kind} / {e}")
            figures.append(f"{kind}/{e} {cov:.2f} {changed:.1%}")
    print("   coverage, changed:", "; ".join(figures))


@test
def without_the_addon_workbench_and_cycles_show_a_shell():
    # the failure the add-on fixes, so that the checks above can fail
    ref = original_renders(["WORKBENCH", "EEVEE", "CYCLES"])
    fresh(setup_on_import=False)
    import_gltf(files()["primitive"])
    frame()
    for e in ("WORKBENCH", "CYCLES"):
        _, changed, _ = outline_measures(ref[e], render(e, "plain-import"))
        assert changed > 0.5, f"{e}: a plain import changed only {changed:.1%}"
    assert_outline(ref["EEVEE"], render("EEVEE", "plain-import"), "plain import / EEVEE")


@test
def viewport_path_no_shell_in_solid_outline_in_eevee_and_cycles():
    # The viewport does not run the render-time culling (Is Viewport): Solid mode must draw no
    # shell, Material Preview (Eevee) and Rendered (Cycles) the outline from the material alone.
    ref = original_renders(["WORKBENCH", "EEVEE", "CYCLES"])
    for kind in ("primitive", "mesh"):
        fresh()
        import_gltf(files()[kind])
        frame()
        for o in bpy.context.scene.objects:
            for m in outline_mods(o):
                m.show_render = False
        assert_no_outline(ref["WORKBENCH"], render("WORKBENCH", f"viewport-{kind}"), f"viewport {kind} / WORKBENCH")
        for e in ("EEVEE", "CYCLES"):
            assert_outline(ref[e], render(e, f"viewport-{kind}"), f"viewport {kind} / {e}")


@test
def cycles_bounce_and_shadow_rays_pass_the_hull():
    # World light and two diffuse bounces, many samples: rays leaving the body meet its hull
    # from inside; the body must be as bright as without a hull (a plain import is far darker).
    def setup(scene):
        scene.cycles.samples = 24
        scene.cycles.max_bounces = 2
        scene.cycles.diffuse_bounces = 2
        scene.cycles.filter_width = 1.5
        scene.render.resolution_x = scene.render.resolution_y = 64

    def mean_luma(px, mask):
        return float((0.2126 * px[..., 0] + 0.7152 * px[..., 1] + 0.0722 * px[..., 2])[mask].mean())

    lumas = {}
    for name, path, setup_on_import in (("original", files()["plain"], True), ("baked", files()["primitive"], True), ("plain", files()["primitive"], False)):
        scene = fresh(setup_on_import)
        import_gltf(path)
        frame()
        setup(scene)
        px = render("CYCLES", f"bounce-{name}", world_light=1.5)
        if name == "original":
            mask = px[..., 3] > 0.99
            # the body's inner pixels only: the rim is drawn over the silhouette's edge pixels
            for _ in range(2):
                mask &= np.roll(mask, 1, 0) & np.roll(mask, -1, 0) & np.roll(mask, 1, 1) & np.roll(mask, -1, 1)
        lumas[name] = mean_luma(px, mask)
    print(f"   mean body luma: original {lumas['original']:.3f}, baked {lumas['baked']:.3f}, plain import {lumas['plain']:.3f}")
    assert abs(lumas["baked"] - lumas["original"]) <= 0.1 * lumas["original"], lumas
    assert lumas["plain"] < 0.5 * lumas["original"], f"the test cannot fail: a plain import is as bright ({lumas})"


def ground_shadow(scene, engine, name, cast):
    """A ground plane under the knot, lit by a shadow-casting sun alone: (luma of the render,
    what the camera sees of the knot and its outline without the ground)."""
    scene.celhull.cast_shadows = cast
    frame(direction=(0.3, -0.6, 1.0))
    sun = scene.objects["sun"]
    sun.rotation_euler = (math.radians(50), math.radians(10), math.radians(-30))
    sun.data.use_shadow = True
    alone = render(engine, f"{name}-alone", world_light=0.0)[..., 3] > 0.01
    bpy.ops.mesh.primitive_plane_add(size=40, location=(0, 0, min(p.z for p in body_points()) - 0.02))
    px = render(engine, name, world_light=0.0)
    return 0.2126 * px[..., 0] + 0.7152 * px[..., 1] + 0.0722 * px[..., 2], alone


@test
def hulls_cast_no_shadow_unless_asked():
    thick = bake(ARGS.knot, os.path.join(ARGS.work, "knot.thick.glb"), "--width-frac", "0.04")
    for engine in ("EEVEE", "CYCLES"):
        shots = {}
        for name, path, cast in (("original", files()["plain"], False), ("baked", thick, False), ("cast", thick, True)):
            scene = fresh()
            import_gltf(path)
            shots[name] = ground_shadow(scene, engine, f"shadow-{name}", cast)
        # dark ground, outside what any of the three shows of the knot and its outline
        ground = ~grown(shots["original"][1] | shots["baked"][1] | shots["cast"][1])
        o, b, c = (int(((shots[n][0] < 0.05) & ground).sum()) for n in ("original", "baked", "cast"))
        print(f"   {engine}: shadow px original {o}, baked {b}, baked with hull shadows {c}")
        assert o > 200, f"{engine}: no shadow to compare ({o} px)"
        assert abs(b - o) <= 0.02 * o + 5, f"{engine}: the hull casts a shadow ({b} px against {o})"
        assert c > o * 1.05, f"{engine}: the shadow toggle does nothing ({c} px against {o})"
        # and with hull shadows the body is not shadowed by its own hull
        body = shots["original"][1] & shots["cast"][1]
        lit_o = float((shots["original"][0][body] > 0.05).mean())
        lit_c = float((shots["cast"][0][body] > 0.05).mean())
        assert lit_c > 0.8 * lit_o, f"{engine}: hull shadows darken the body ({lit_c:.2f} lit against {lit_o:.2f})"


@test
def panel_shows_and_hides_outlines():
    ref = original_renders(["WORKBENCH", "EEVEE", "CYCLES"])
    fresh()
    import_gltf(files()["primitive"])
    frame()
    scene = bpy.context.scene
    scene.celhull.show = False
    for e in ("WORKBENCH", "EEVEE", "CYCLES"):
        assert_no_outline(ref[e], render(e, "hidden"), f"hidden / {e}")
    scene.celhull.show = True
    for e in ("WORKBENCH", "EEVEE"):
        assert_outline(ref[e], render(e, "shown"), f"shown again / {e}")


@test
def select_hulls_selects_hull_objects_and_hulled_bodies():
    for kind in ("mesh", "primitive"):
        fresh()
        objs = import_gltf(files()[kind])
        bpy.ops.mesh.primitive_cube_add(location=(5, 0, 0))
        assert "FINISHED" in bpy.ops.celhull.select_hulls()
        selected = set(bpy.context.selected_objects)
        out = addon().outline
        want = {o for o in objs if out.is_hull_object(o)} if kind == "mesh" else {o for o in objs if o.type == "MESH"}
        assert selected == want, (kind, selected, want)


def snapshot(obj):
    """What a rebake must leave alone on an object."""
    me = obj.data
    return (len(me.vertices), len(me.polygons), [m.name if m else None for m in me.materials], tuple(obj.location), [m.name for m in obj.modifiers])


def rebake_selected(obj, width, color):
    scene = bpy.context.scene
    scene.celhull.width = width
    scene.celhull.color = color
    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    assert "FINISHED" in bpy.ops.celhull.rebake()


@test
def rebake_adds_a_hull_and_leaves_everything_else():
    scene = fresh()
    objs = import_gltf(files()["plain"])
    knot = next(o for o in objs if o.type == "MESH")
    bpy.ops.mesh.primitive_cube_add(location=(6, 0, 0))
    cube = bpy.context.active_object
    knot_before, cube_before = snapshot(knot), snapshot(cube)
    names_before = {c: {i.name for i in getattr(bpy.data, c)} for c in ("objects", "meshes", "materials", "images", "armatures")}
    knot.location.x += 0.5  # a transform of its own: the hull must follow it
    knot_before = snapshot(knot)
    rebake_selected(knot, 0.05, (1.0, 0.0, 0.0))
    out = addon().outline
    hulls = [c for c in knot.children if out.is_hull_object(c)]
    assert len(hulls) == 1, knot.children
    assert snapshot(knot) == knot_before and snapshot(cube) == cube_before
    assert bpy.context.selected_objects == [knot] and bpy.context.view_layer.objects.active == knot
    for c, before in names_before.items():
        new = {i.name for i in getattr(bpy.data, c)} - before
        if c == "objects":
            assert new == {hulls[0].name}, new
        elif c == "meshes":
            assert new == {hulls[0].data.name}, new
        elif c == "materials":
            assert all(out.is_outline_material(bpy.data.materials[n]) or "(render)" in n or n == out.HIDDEN_NAME for n in new), new
        else:
            assert not new, (c, new)
    mat = out.outline_materials_of(hulls[0])[0]
    assert mat["celhull"]["color"].lower() == "#ff0000", mat["celhull"].to_dict()
    # the hull is the width from the body, in world space
    hv = [hulls[0].matrix_world @ v.co for v in hulls[0].data.vertices]
    kv = [knot.matrix_world @ v.co for v in knot.data.vertices]
    from mathutils.kdtree import KDTree

    tree = KDTree(len(kv))
    for i, p in enumerate(kv):
        tree.insert(p, i)
    tree.balance()
    dists = sorted(tree.find(p)[2] for p in hv)
    median = dists[len(dists) // 2]
    assert 0.042 < median < 0.06, f"hull {median:.4f} from the body, asked 0.05"
    frame(only=[knot])
    px = render("EEVEE", "rebake-red")
    ref_mask = render_mask_of_bodies(scene)
    ring = grown(ref_mask) & ~ref_mask
    red = (px[..., 3] > 0.5) & (px[..., 0] > 0.5) & (px[..., 1] < 0.2) & (px[..., 2] < 0.2)
    assert red[ring].mean() > 0.9, f"the red rim covers {red[ring].mean():.2f} of the ring"


def grown(mask):
    g = mask.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            g |= np.roll(np.roll(mask, dy, 0), dx, 1)
    return g


def render_mask_of_bodies(scene):
    scene.celhull.show = False
    px = render("WORKBENCH", "mask")
    scene.celhull.show = True
    return px[..., 3] > 0.5


@test
def rebake_replaces_primitive_hulls_and_is_repeatable():
    ref = original_renders(["WORKBENCH", "CYCLES"])
    fresh()
    objs = import_gltf(files()["primitive"])
    knot = next(o for o in objs if o.type == "MESH")
    out = addon().outline
    body_faces = sum(1 for p in knot.data.polygons if not out.is_outline_material(knot.data.materials[p.material_index]))
    for _ in range(2):
        rebake_selected(knot, 0.054, (0.0, 0.0, 0.0))  # the 0.015 of the diagonal of files()
        assert not out.outline_materials_of(knot), "the old hull faces are still in the body"
        assert len(knot.data.polygons) == body_faces
        assert not outline_mods(knot)
        assert len([c for c in knot.children if out.is_hull_object(c)]) == 1
        assert len([m for m in bpy.data.materials if out.is_outline_material(m)]) == 1, "old outline materials left behind"
    frame()
    for e in ("WORKBENCH", "CYCLES"):
        assert_outline(ref[e], render(e, "rebaked"), f"rebaked / {e}")


@test
def rebake_follows_armature_and_shape_keys():
    fresh()
    bpy.ops.mesh.primitive_cylinder_add(vertices=16, depth=2.0, radius=0.3, location=(0, 0, 1))
    body = bpy.context.active_object
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.subdivide(number_cuts=6)
    bpy.ops.object.mode_set(mode="OBJECT")
    bpy.ops.object.armature_add(location=(0, 0, 0))
    arm = bpy.context.active_object
    bpy.ops.object.mode_set(mode="EDIT")
    eb = arm.data.edit_bones[0]
    eb.head, eb.tail = (0, 0, 0), (0, 0, 1)
    eb2 = arm.data.edit_bones.new("top")
    eb2.head, eb2.tail, eb2.parent = (0, 0, 1), (0, 0, 2), eb
    bpy.ops.object.mode_set(mode="OBJECT")
    lower, upper = body.vertex_groups.new(name=arm.data.bones[0].name), body.vertex_groups.new(name="top")
    for v in body.data.vertices:
        (upper if v.co.z > 0 else lower).add([v.index], 1.0, "REPLACE")
    mod = body.modifiers.new("Armature", "ARMATURE")
    mod.object = arm
    body.shape_key_add(name="Basis")
    key = body.shape_key_add(name="fat")
    for kv, v in zip(key.data, body.data.vertices):
        kv.co = v.co + Vector((v.co.x, v.co.y, 0)) * 0.5
    rebake_selected(body, 0.02, (0.0, 0.0, 0.0))
    out = addon().outline
    hull = next(c for c in body.children if out.is_hull_object(c))
    arm_mods = [m for m in hull.modifiers if m.type == "ARMATURE"]
    assert arm_mods and arm_mods[0].object == arm and hull.modifiers[-1] in outline_mods(hull), [m.name for m in hull.modifiers]
    assert {g.name for g in hull.vertex_groups} >= {"top", arm.data.bones[0].name}
    assert hull.data.shape_keys is not None and "fat" in hull.data.shape_keys.key_blocks
    # pose: bend the top bone and open the shape key; the hull must stay the width from the body
    arm.pose.bones["top"].rotation_mode = "XYZ"
    arm.pose.bones["top"].rotation_euler = (math.radians(60), 0, 0)
    body.data.shape_keys.key_blocks["fat"].value = 1.0
    dg = bpy.context.evaluated_depsgraph_get()
    dg.update()
    hb = hull.evaluated_get(dg).to_mesh()
    bb = body.evaluated_get(dg).to_mesh()
    from mathutils.kdtree import KDTree

    tree = KDTree(len(bb.vertices))
    for i, v in enumerate(bb.vertices):
        tree.insert(body.matrix_world @ v.co, i)
    tree.balance()
    top = [hull.matrix_world @ v.co for v in hb.vertices]
    dists = sorted(tree.find(p)[2] for p in top)
    far = dists[int(len(dists) * 0.95)]
    hull.evaluated_get(dg).to_mesh_clear()
    body.evaluated_get(dg).to_mesh_clear()
    assert far < 0.06, f"posed, 5% of the hull is more than {far:.3f} from the body (width 0.02): it does not follow"


def celhull_package():
    """The celhull Python package given by --celhull-python (importable here), or None: then a
    loud note, and a failure under CI."""
    module = addon().rebake.celhull_module()
    if module is None:
        message = "*** the celhull Python package is not importable (run.sh ... --celhull-python DIR): its re-bake path is NOT tested ***"
        print(f"   {message}")
        assert not os.environ.get("CI"), message
    return module


def hull_points(body):
    out = addon().outline
    hull = next(c for c in body.children if out.is_hull_object(c))
    return sorted(tuple(round(x, 5) for x in hull.matrix_world @ v.co) for v in hull.data.vertices)


@test
def rebake_in_process_and_with_the_binary_make_the_same_hull():
    module = celhull_package()
    if module is None:
        return
    fresh()
    knot = next(o for o in import_gltf(files()["plain"]) if o.type == "MESH")
    rb = addon().rebake
    # the operator bakes in process: no binary is needed
    bpy.context.preferences.addons[ADDON].preferences.celhull_path = "/no/such/celhull"
    rebake_selected(knot, 0.03, (0.0, 0.5, 1.0))
    in_process = hull_points(knot)
    assert in_process, "no hull vertices"
    assert addon().outline.outline_materials_of(next(c for c in knot.children if addon().outline.is_hull_object(c)))[0]["celhull"]["color"].lower() == addon().outline.hex_color((0.0, 0.5, 1.0)).lower()
    # the same re-bake through the binary, the module put aside: the same hull
    rb.rebake(bpy.context, knot, 0.03, (0.0, 0.5, 1.0), ARGS.celhull, module=None)
    assert hull_points(knot) == in_process, "the binary's hull differs from the in-process one"
    assert len([c for c in knot.children if addon().outline.is_hull_object(c)]) == 1
    print(f"   in process: celhull {module.__version__} from {os.path.dirname(module.__file__)}")


@test
def rebake_errors_leave_the_scene_unchanged():
    fresh()
    objs = import_gltf(files()["plain"])
    knot = next(o for o in objs if o.type == "MESH")
    before = (sorted(o.name for o in bpy.data.objects), sorted(m.name for m in bpy.data.meshes), snapshot(knot))
    rb = addon().rebake

    class Failing:
        """A celhull package whose bake fails as a bad file does."""

        class Error(Exception):
            pass

        @staticmethod
        def bake(src, dst, **options):
            raise Failing.Error(f"{src}: bad JSON at line 1")

    # the binary path (no package), then the in-process path (a failing package, the real one)
    cases = [(None, None, 0.02, "not found"), (ARGS.celhull, None, 0.0, "more than 0"), ("/bin/false", None, 0.02, "exited 1"),
             (None, Failing, 0.02, "bad JSON at line 1")]
    if celhull_package() is not None:
        cases.append((None, celhull_package(), 0.0, "more than 0"))
    for binary, module, width, want in cases:
        try:
            rb.rebake(bpy.context, knot, width, (0, 0, 0), binary, module=module)
            raise AssertionError(f"no error for binary={binary} module={module} width={width}")
        except rb.RebakeError as e:
            assert want in str(e), str(e)
        after = (sorted(o.name for o in bpy.data.objects), sorted(m.name for m in bpy.data.meshes), snapshot(knot))
        assert after == before, (binary, after, before)
    assert rb.find_celhull("/no/such/celhull") is None


@test
def double_sided_outline_materials_stay_double_sided():
    # never celhull's: the add-on draws what the file says (the suite's negative control relies on it)
    ref = original_renders(["WORKBENCH", "EEVEE", "CYCLES"])
    fresh(setup_on_import=False)
    objs = import_gltf(files()["primitive"])
    knot = next(o for o in objs if o.type == "MESH")
    out = addon().outline
    out.outline_materials_of(knot)[0].use_backface_culling = False  # what doubleSided: true imports as
    assert "FINISHED" in bpy.ops.celhull.setup()
    frame()
    for e in ("WORKBENCH", "EEVEE", "CYCLES"):
        _, changed, _ = outline_measures(ref[e], render(e, "double-sided"))
        assert changed > 0.5, f"{e}: a double-sided hull was culled ({changed:.1%} changed)"


@test
def camera_changes_before_render_are_followed():
    ref = original_renders(["WORKBENCH"])
    fresh()
    import_gltf(files()["primitive"])
    scene = bpy.context.scene
    # the outlines were set up for the first camera, which stays at the origin, inside the knot
    other = bpy.data.objects.new("other camera", bpy.data.cameras.new("other camera"))
    scene.collection.objects.link(other)
    scene.camera = other
    frame()
    assert_outline(ref["WORKBENCH"], render("WORKBENCH", "camera-switch"), "after a camera switch / WORKBENCH")
    mod = outline_mods(next(o for o in scene.objects if outline_mods(o)))[0]
    ids = dict(addon().compat.group_inputs(mod.node_group))
    assert mod[ids["Camera"]] == other


def read_tga(path):
    """RGBA (0..1, top row first) of an uncompressed 32-bit TGA, read from the file itself."""
    with open(path, "rb") as f:
        data = f.read()
    w, h, bpp, desc = struct.unpack("<HHBB", data[12:18])
    assert data[2] == 2 and bpp == 32, f"{path}: not an uncompressed 32-bit TGA"
    px = np.frombuffer(data[18 + data[0]:18 + data[0] + w * h * 4], dtype=np.uint8).reshape(h, w, 4)
    return (px if desc & 0x20 else px[::-1])[..., [2, 1, 0, 3]].astype(np.float32) / 255


@test
def solid_renders_one_after_another_all_show_the_outline():
    # A session that moves the camera before every Solid render (as the conformance suite, or a
    # user pressing F12 again): Workbench renders are deterministic, so every render from one
    # camera must show as many outline pixels as the best of them. Before the fix about one in
    # 70 showed none (tools/blender/tests/solid_cameras.py is the long version of this).
    small_parts = bake(os.path.join(os.path.dirname(ARGS.knot), "small-parts.glb"), os.path.join(ARGS.work, "small-parts.glb"))
    views = [(0.55, -1.0, 0.45), (-0.6, 0.7, 0.6), (1.0, 0.0, -0.2), (-0.4, -0.3, 1.0), (0.1, 1.0, 0.1), (-1.0, -0.5, -0.5)]
    seen = {}
    n = 0
    for _ in range(5):
        for path in (files()["primitive"], small_parts):
            scene = fresh()
            import_gltf(path)
            scene.render.engine = "BLENDER_WORKBENCH"
            scene.render.resolution_x = scene.render.resolution_y = 256  # (seen at 256 px, never at 96)
            scene.render.image_settings.file_format = "TARGA_RAW"
            scene.render.image_settings.color_mode = "RGBA"
            for k in list(range(len(views))) * 2:
                frame(views[k])
                scene.render.filepath = os.path.join(ARGS.work, "solid-run.tga")
                bpy.ops.render.render(write_still=True)
                px = read_tga(scene.render.filepath)
                luma = 0.2126 * px[..., 0] + 0.7152 * px[..., 1] + 0.0722 * px[..., 2]
                seen.setdefault((path, k), []).append(int(((px[..., 3] > 0.5) & (luma < 0.05)).sum()))
                n += 1
                alpha = [m.diffuse_color[3] for m in bpy.data.materials if addon().outline.is_outline_material(m)]
                assert alpha and max(alpha) == 0.0, f"viewport alpha of the outline materials after a render: {alpha}"
    bad = [(os.path.basename(p), k, d) for (p, k), ds in seen.items() for d in ds if d < 0.8 * max(ds)]
    assert all(max(ds) > 20 for ds in seen.values()), f"a view with no outline in any render: {seen}"
    print(f"   {n} Solid renders, {len(bad)} without their outline")
    assert not bad, f"{len(bad)} of {n} renders lost their outline (file, view, outline px): {bad[:5]}"


@test
def disabling_unregisters():
    addon_utils.disable(ADDON, default_set=True)
    assert not hasattr(bpy.types.Scene, "celhull")
    for handlers in (bpy.app.handlers.render_pre, bpy.app.handlers.render_post, bpy.app.handlers.render_cancel):
        assert not any(getattr(h, "__module__", "").startswith(ADDON) for h in handlers)
    addon_utils.enable(ADDON, default_set=True)


# ------------------------------------------------------------------ runner
def main():
    global ARGS
    p = argparse.ArgumentParser()
    p.add_argument("--zip", required=True)
    p.add_argument("--celhull", required=True)
    p.add_argument("--knot", required=True)
    p.add_argument("--work", required=True)
    p.add_argument("--only", default="")
    p.add_argument("--celhull-python", default="", help="a folder holding the celhull Python package (pip install --target)")
    ARGS = p.parse_args(sys.argv[sys.argv.index("--") + 1:])
    if ARGS.celhull_python:
        # where a user installs it: the user scripts' addons/modules, on Blender's sys.path
        import importlib
        import shutil

        modules = os.path.join(os.environ.get("BLENDER_USER_SCRIPTS", ""), "addons", "modules")
        assert modules in sys.path, f"{modules} is not on Blender's sys.path: {sys.path}"
        shutil.copytree(ARGS.celhull_python, modules, dirs_exist_ok=True)
        importlib.invalidate_caches()
    os.makedirs(ARGS.work, exist_ok=True)
    # installed as a user does it (into BLENDER_USER_SCRIPTS, set by run.sh to a temporary folder)
    assert os.environ.get("BLENDER_USER_SCRIPTS"), "run through tools/blender/tests/run.sh (BLENDER_USER_SCRIPTS unset)"
    assert "FINISHED" in bpy.ops.preferences.addon_install(filepath=ARGS.zip, overwrite=True)
    assert "FINISHED" in bpy.ops.preferences.addon_enable(module=ADDON)
    failed = []
    ran = 0
    t_all = time.time()
    for t in TESTS:
        if ARGS.only and ARGS.only not in t.__name__:
            continue
        ran += 1
        t0 = time.time()
        try:
            t()
            print(f"ok   {t.__name__} ({time.time() - t0:.1f} s)")
        except Exception:
            failed.append(t.__name__)
            print(f"FAIL {t.__name__} ({time.time() - t0:.1f} s)")
            traceback.print_exc()
    print(f"\nblender add-on tests: {'FAILED' if failed else 'PASSED'}: {ran - len(failed)} passed, {len(failed)} failed "
          f"in {time.time() - t_all:.0f} s (Blender {bpy.app.version_string})")
    if failed:
        for n in failed:
            print(f"  - {n}")
        sys.exit(1)


main()
