"""Re-bakes one object's outline with celhull: in process when Blender's Python can import the
celhull package (`pip install --target` a folder on Blender's sys.path), else with the celhull
command-line tool.

The object (without its old hull) is exported to a temporary GLB, baked with `--hull-as mesh`
(`celhull.bake(..., hull_as="mesh")` in process), and only the new hull comes back: it becomes a
child object of the original, which keeps everything else it had (modifiers, materials, custom
data). Nothing else in the scene is touched: the temporary copy and everything the import
brought besides the hull are removed again.
"""

import os
import shutil
import subprocess
import tempfile

import bmesh
import bpy
from mathutils import Matrix, kdtree

from . import outline

#: Longest a bake may take before it is given up (seconds).
BAKE_TIMEOUT = 300


class RebakeError(Exception):
    """A rebake that could not be done; its message is one line for the user."""


def find_celhull(configured=""):
    """The celhull binary: the configured path if it is one, else `celhull` on PATH, else None."""
    if configured:
        path = bpy.path.abspath(configured)
        if os.path.isfile(path) and os.access(path, os.X_OK):
            return path
        return None
    return shutil.which("celhull")


def celhull_module():
    """The celhull Python package when it can be imported here (a bake in process), else None."""
    try:
        import celhull
    except ImportError:
        return None
    # an unrelated module or folder of that name is not ours
    return celhull if callable(getattr(celhull, "bake", None)) and hasattr(celhull, "Error") else None


def body_of(obj):
    """The object a rebake works on: a hull object's body (its parent), or the object itself."""
    if outline.is_hull_object(obj) and obj.parent is not None and obj.parent.type == "MESH":
        return obj.parent
    return obj


def _strip_hull_faces(mesh):
    """Removes the faces and slots of outline materials from a mesh; returns how many faces."""
    slots = [i for i, m in enumerate(mesh.materials) if outline.is_outline_material(m)]
    if not slots:
        return 0
    bm = bmesh.new()
    bm.from_mesh(mesh)
    doomed = [f for f in bm.faces if f.material_index in slots]
    n = len(doomed)
    bmesh.ops.delete(bm, geom=doomed, context="FACES")
    loose = [v for v in bm.verts if not v.link_faces]
    bmesh.ops.delete(bm, geom=loose, context="VERTS")
    bm.to_mesh(mesh)
    bm.free()
    for i in reversed(slots):
        mesh.materials.pop(index=i)
    mesh.update()
    return n


def _remove_object(obj):
    data = obj.data
    bpy.data.objects.remove(obj, do_unlink=True)
    if data is not None and data.users == 0:
        if isinstance(data, bpy.types.Mesh):
            bpy.data.meshes.remove(data)
        elif isinstance(data, bpy.types.Armature):
            bpy.data.armatures.remove(data)


def _remove_unused_outline(mat):
    """Removes an outline material nothing uses any more, and its render twin."""
    if mat is None or mat.users > 0:
        return
    ours = mat.get(outline.PROP)
    twin = bpy.data.materials.get(ours.get("render_twin")) if ours is not None and isinstance(ours.get("render_twin"), str) else None
    bpy.data.materials.remove(mat)
    if twin is not None and twin.users == 0:
        bpy.data.materials.remove(twin)


def _export_copy(context, obj, path):
    """Exports obj without its hull (and unskinned, in its rest pose) as a GLB at its world
    transform, so that celhull's world-space width is right."""
    copy = obj.copy()
    copy.data = obj.data.copy()
    copy.name = f"{obj.name} (celhull bake)"
    context.scene.collection.objects.link(copy)
    copy.parent = None
    copy.matrix_world = obj.matrix_world.copy()
    for mod in list(copy.modifiers):
        if mod.type == "ARMATURE" or mod in outline.outline_modifiers(copy):
            copy.modifiers.remove(mod)
    _strip_hull_faces(copy.data)
    has_keys = copy.data.shape_keys is not None and len(copy.data.shape_keys.key_blocks) > 1
    try:
        for o in context.view_layer.objects:
            o.select_set(False)
        copy.select_set(True)
        context.view_layer.objects.active = copy
        kwargs = dict(
            filepath=path,
            export_format="GLB",
            use_selection=True,
            # shape keys cannot be exported with modifiers applied: keep the morphs then
            export_apply=not has_keys,
            export_animations=False,
            export_skins=False,
            export_image_format="NONE",
            export_extras=False,
            export_cameras=False,
            export_lights=False,
            export_yup=True,
        )
        props = bpy.ops.export_scene.gltf.get_rna_type().properties.keys()
        kwargs = {k: v for k, v in kwargs.items() if k in props}
        result = bpy.ops.export_scene.gltf(**kwargs)
        if "FINISHED" not in result or not os.path.isfile(path):
            raise RebakeError(f"exporting {obj.name} to glTF failed")
    finally:
        mesh = copy.data
        bpy.data.objects.remove(copy, do_unlink=True)
        if mesh.users == 0:
            bpy.data.meshes.remove(mesh)


def _bake_in_process(module, src, dst, width, color):
    try:
        module.bake(src, dst, hull_as="mesh", width=float(width), color=outline.hex_color(color), force=True)
    except module.Error as e:
        raise RebakeError(f"celhull bake: {e}") from e
    except (TypeError, ValueError) as e:
        raise RebakeError(f"celhull bake: {e}") from e
    if not os.path.isfile(dst):
        raise RebakeError("celhull bake wrote no file")


def _bake(binary, src, dst, width, color):
    args = [binary, "bake", src, "-o", dst, "--hull-as", "mesh", "--width", repr(float(width)), "--color", outline.hex_color(color), "-q"]
    try:
        r = subprocess.run(args, capture_output=True, text=True, timeout=BAKE_TIMEOUT)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise RebakeError(f"running {binary}: {e}") from e
    if r.returncode != 0 or not os.path.isfile(dst):
        msg = (r.stderr or r.stdout).strip().splitlines()
        raise RebakeError(f"celhull bake exited {r.returncode}: {msg[0] if msg else 'no message'}")


def _import_hulls(context, path):
    """Imports a baked GLB and keeps only its hull objects; returns them."""
    before = set(bpy.data.objects)
    mats_before = set(bpy.data.materials)
    result = bpy.ops.import_scene.gltf(filepath=path)
    if "FINISHED" not in result:
        raise RebakeError("importing the baked file failed")
    new = [o for o in bpy.data.objects if o not in before]
    hulls = [o for o in new if outline.is_hull_object(o)]
    for o in new:
        if o not in hulls:
            for child in o.children:
                if child in hulls:
                    mw = child.matrix_world.copy()
                    child.parent = None
                    child.matrix_world = mw
    for o in new:
        if o not in hulls:
            _remove_object(o)
    keep = {s.material for h in hulls for s in h.material_slots}
    for mat in [m for m in bpy.data.materials if m not in mats_before and m not in keep]:
        if mat.users == 0:
            bpy.data.materials.remove(mat)
    if not hulls:
        raise RebakeError("celhull made no hull (nothing to outline: no triangles, or every material transparent?)")
    return hulls


def _follow_skin(hull, body):
    """Lets a hull deform with its body's armature: the vertex weights of the nearest body vertex
    (in the rest pose) and an Armature modifier like the body's."""
    arm = next((m for m in body.modifiers if m.type == "ARMATURE" and m.object is not None), None)
    if arm is None or not body.vertex_groups:
        return
    tree = kdtree.KDTree(len(body.data.vertices))
    for v in body.data.vertices:
        tree.insert(v.co, v.index)
    tree.balance()
    names = {g.index: g.name for g in body.vertex_groups}
    groups = {}
    for name in names.values():
        groups[name] = hull.vertex_groups.get(name) or hull.vertex_groups.new(name=name)
    for hv in hull.data.vertices:
        _, index, _ = tree.find(hv.co)
        for ge in body.data.vertices[index].groups:
            groups[names[ge.group]].add([hv.index], ge.weight, "REPLACE")
    mod = hull.modifiers.new(arm.name, "ARMATURE")
    mod.object = arm.object
    mod.use_deform_preserve_volume = arm.use_deform_preserve_volume
    mod.use_vertex_groups = True
    mod.use_bone_envelopes = arm.use_bone_envelopes


def _follow_shape_keys(hull, body):
    """Drives the hull's shape keys by the body's keys of the same name."""
    hk = hull.data.shape_keys
    bk = body.data.shape_keys
    if hk is None or bk is None:
        return
    # celhull gives the hull the body's targets in the body's order (glTF requires it); the
    # names come back only when the hull mesh carries them, so the order decides
    names = [b.name for b in bk.key_blocks[1:]]
    for i, block in enumerate(hk.key_blocks[1:]):
        source = block.name if block.name in names else (names[i] if i < len(names) else None)
        if source is None:
            continue
        block.name = source
        fc = block.driver_add("value")
        drv = fc.driver
        drv.type = "AVERAGE"
        var = drv.variables.new()
        var.name = "value"
        var.targets[0].id_type = "KEY"
        var.targets[0].id = bk
        var.targets[0].data_path = f'key_blocks["{source}"].value'


#: `rebake`'s default module: whatever `celhull_module()` finds.
FIND = object()


def rebake(context, obj, width, color, binary, module=FIND):
    """Replaces obj's outline by a new bake at `width` (scene units) and linear `color`, with the
    celhull package `module` in process (by default the importable one) or, when there is none
    (None), the celhull `binary`. Returns the new hull objects. Raises RebakeError (the scene
    unchanged) when it cannot."""
    if module is FIND:
        module = celhull_module()
    if obj is None or obj.type != "MESH":
        raise RebakeError("select a mesh object to re-bake")
    if module is None and not binary:
        raise RebakeError("the celhull binary was not found: put it on PATH or set it in the add-on's preferences (or install the celhull Python package)")
    if not (width > 0):
        raise RebakeError("the outline width must be more than 0")
    selected = [o for o in context.view_layer.objects if o.select_get()]
    active = context.view_layer.objects.active
    tmp = tempfile.mkdtemp(prefix="celhull-rebake-")
    try:
        src = os.path.join(tmp, "object.glb")
        dst = os.path.join(tmp, "object.outlined.glb")
        _export_copy(context, obj, src)
        if module is not None:
            _bake_in_process(module, src, dst, width, color)
        else:
            _bake(binary, src, dst, width, color)
        hulls = _import_hulls(context, dst)
    except Exception:
        _restore_selection(context, selected, active)
        raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    # The new hull is ready: only now is the old one removed.
    old_mats = {s.material for c in obj.children if outline.is_hull_object(c) for s in c.material_slots}
    old_mats |= {m for m in obj.data.materials if outline.is_outline_material(m)}
    for child in list(obj.children):
        if outline.is_hull_object(child):
            _remove_object(child)
    if any(outline.is_outline_material(m) for m in obj.data.materials):
        if obj.data.users > 1:  # a shared mesh: the other objects keep theirs
            obj.data = obj.data.copy()
        _strip_hull_faces(obj.data)
    for mod in outline.outline_modifiers(obj):
        obj.modifiers.remove(mod)
    for mat in old_mats:
        _remove_unused_outline(mat)

    collections = obj.users_collection
    for hull in hulls:
        for c in list(hull.users_collection):
            c.objects.unlink(hull)
        for c in collections:
            c.objects.link(hull)
        hull.parent = obj
        hull.matrix_parent_inverse = Matrix.Identity(4)
        hull.matrix_basis = Matrix.Identity(4)
        hull.name = f"{obj.name} outline"
        # the armature deforms the hull before the outline modifier culls it: set up afterwards
        for mod in outline.outline_modifiers(hull):
            hull.modifiers.remove(mod)
        _follow_skin(hull, obj)
        _follow_shape_keys(hull, obj)
    settings = context.scene.celhull
    outline.setup(hulls, context.scene, settings.show)
    if settings.cast_shadows:
        outline.set_cast_shadows(hulls, True)
    _restore_selection(context, selected, active)
    return hulls


def _restore_selection(context, selected, active):
    for o in context.view_layer.objects:
        o.select_set(o in selected)
    if active is not None and active.name in context.view_layer.objects:
        context.view_layer.objects.active = active
