"""celhull for Blender: baked inverted-hull outlines that look right in every render engine.

Enable it, then File > Import > glTF 2.0 a file baked by celhull: its outlines are set up for
Solid (Workbench), Material Preview and Eevee, and Cycles. The sidebar's celhull tab (N) shows
or hides them, selects the hulls, toggles their shadows and re-bakes the selected object.
"""

bl_info = {
    "name": "celhull outlines",
    "author": "celhull developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "File > Import > glTF 2.0; View3D > Sidebar > celhull",
    "description": "Baked celhull outlines in Solid, Eevee and Cycles; re-bake with the celhull tool",
    "category": "Import-Export",
}

# Before anything imports io_scene_gltf2: Debian 12's Blender 3.4 importer needs numpy's
# removed aliases (np.bool & co.) to import any file at all.
from . import compat  # noqa: E402

compat.restore_numpy_aliases()

import bpy  # noqa: E402
from bpy.app.handlers import persistent  # noqa: E402

from . import outline, ui  # noqa: E402


class glTF2ImportUserExtension:
    """Hook that io_scene_gltf2 calls on every glTF import while this add-on is enabled."""

    def __init__(self):
        self.enabled = ui.preferences().setup_on_import if ui.preferences() else True

    def gather_import_scene_after_animation_hook(self, gltf_scene, blender_scene, gltf):
        """After the importer made every object: set up the outlines of those it made."""
        if not self.enabled:
            return
        objects = []
        for vnode in getattr(gltf, "vnodes", {}).values():
            obj = getattr(vnode, "blender_object", None)
            if obj is not None:
                objects.append(bpy.data.objects.get(obj) if isinstance(obj, str) else obj)
        scene = blender_scene if isinstance(blender_scene, bpy.types.Scene) else bpy.context.scene
        show = scene.celhull.show if hasattr(scene, "celhull") else True
        mats, objs, hulls = outline.setup([o for o in objects if o is not None], scene, show)
        if objs:
            print(f"celhull: outlines set up on {objs} object(s) ({mats} outline material(s), {hulls} hull object(s))")


def register_panel():
    """Called by the glTF importer's file browser: shows this add-on's option there."""
    try:
        bpy.utils.register_class(ui.CELHULL_PT_gltf_import)
    except ValueError:  # already registered
        pass

    def unregister_panel():
        try:
            bpy.utils.unregister_class(ui.CELHULL_PT_gltf_import)
        except RuntimeError:
            pass

    return unregister_panel


@persistent
def _before_render(scene, *_):
    # final renders cull the hull for the scene's camera, which may have changed since setup
    outline.point_at_camera(scene)
    outline.opaque_for_render(scene)


@persistent
def _after_render(scene, *_):
    outline.restore_after_render()


# (after a file load too: one saved while a render ran keeps no black shell in Solid mode)
_HANDLERS = (("render_pre", _before_render), ("render_post", _after_render), ("render_cancel", _after_render), ("load_post", _after_render))


def register():
    """Registers the add-on's classes, properties and render handlers."""
    compat.restore_numpy_aliases()
    ui.register()
    for name, fn in _HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if fn not in handlers:
            handlers.append(fn)


def unregister():
    """Undoes register(); the outlines already set up stay as they are."""
    for name, fn in _HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if fn in handlers:
            handlers.remove(fn)
    ui.unregister()
