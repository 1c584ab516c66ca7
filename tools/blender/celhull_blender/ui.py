"""The add-on's preferences, scene settings, operators and panels."""

import bpy
from bpy.props import BoolProperty, FloatProperty, FloatVectorProperty, PointerProperty, StringProperty

from . import outline, rebake

ADDON = __package__


def preferences():
    """The add-on's preferences, or None when it is not enabled (e.g. loaded by a test)."""
    addon = bpy.context.preferences.addons.get(ADDON)
    return addon.preferences if addon is not None else None


def _scene_objects(context):
    return list(context.scene.objects)


def _show_changed(self, context):
    outline.set_shown(_scene_objects(context), self.show)


def _shadows_changed(self, context):
    outline.set_cast_shadows(_scene_objects(context), self.cast_shadows)


class CelhullPreferences(bpy.types.AddonPreferences):
    """Where the celhull binary is, and whether imports set up outlines."""

    bl_idname = ADDON

    celhull_path: StringProperty(
        name="celhull binary",
        description="Path of the celhull command-line tool (empty: celhull on PATH)",
        subtype="FILE_PATH",
        default="",
    )
    setup_on_import: BoolProperty(
        name="Set up outlines on glTF import",
        description="Recognise celhull's outlines in every imported glTF file and set them up for every render engine",
        default=True,
    )

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "celhull_path")
        found = rebake.find_celhull(self.celhull_path)
        module = rebake.celhull_module()
        if module is not None:
            layout.label(text=f"Re-bakes in process: celhull {getattr(module, '__version__', '')} (Python package)", icon="CHECKMARK")
        else:
            layout.label(text=f"Using: {found}" if found else "celhull not found (needed only to re-bake)", icon="CHECKMARK" if found else "ERROR")
        layout.prop(self, "setup_on_import")


class CelhullSceneSettings(bpy.types.PropertyGroup):
    """Outline settings of a scene (the sidebar's celhull panel)."""

    show: BoolProperty(name="Show outlines", description="Show the celhull outlines of this scene, in every engine", default=True, update=_show_changed)
    cast_shadows: BoolProperty(
        name="Hulls cast shadows",
        description="Let the hulls cast shadows (off: only the body casts its own)",
        default=False,
        update=_shadows_changed,
    )
    width: FloatProperty(
        name="Width",
        description="Outline width for re-baking, in scene units (world space)",
        default=0.01,
        min=0.0,
        soft_max=1.0,
        precision=4,
        subtype="DISTANCE",
        unit="LENGTH",
    )
    color: FloatVectorProperty(
        name="Colour",
        description="Outline colour for re-baking",
        subtype="COLOR",
        size=3,
        min=0.0,
        max=1.0,
        default=(0.0, 0.0, 0.0),
    )


class CELHULL_OT_setup(bpy.types.Operator):
    """Set up the celhull outlines of every object in the scene (for files imported before the add-on was enabled)"""

    bl_idname = "celhull.setup"
    bl_label = "Set Up Outlines"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        mats, objs, hulls = outline.setup(_scene_objects(context), context.scene, context.scene.celhull.show)
        if context.scene.celhull.cast_shadows:
            outline.set_cast_shadows(_scene_objects(context), True)
        self.report({"INFO"}, f"celhull: {objs} object(s) with outlines, {mats} outline material(s), {hulls} hull object(s)")
        return {"FINISHED"}


class CELHULL_OT_select_hulls(bpy.types.Operator):
    """Select the hulls: hull objects, and the objects whose mesh carries hull faces"""

    bl_idname = "celhull.select_hulls"
    bl_label = "Select Hulls"
    bl_options = {"REGISTER", "UNDO"}

    extend: BoolProperty(name="Extend", description="Keep the current selection", default=False)

    def execute(self, context):
        hulls = [o for o in outline.outlined_objects(context.view_layer.objects) if o.visible_get()]
        if not self.extend:
            for o in context.view_layer.objects:
                o.select_set(False)
        for o in hulls:
            o.select_set(True)
        if hulls:
            context.view_layer.objects.active = hulls[0]
        self.report({"INFO"}, f"celhull: {len(hulls)} hull(s) selected")
        return {"FINISHED"}


class CELHULL_OT_rebake(bpy.types.Operator):
    """Re-bake the outline of the selected objects with celhull (the Python package in process, or the tool), at the panel's width and colour"""

    bl_idname = "celhull.rebake"
    bl_label = "Re-bake Selected"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return any(o.type == "MESH" for o in context.selected_objects)

    def execute(self, context):
        prefs = preferences()
        binary = rebake.find_celhull(prefs.celhull_path if prefs else "")
        settings = context.scene.celhull
        bodies = []
        for o in context.selected_objects:
            b = rebake.body_of(o)
            if b.type == "MESH" and not outline.is_hull_object(b) and b not in bodies:
                bodies.append(b)
        if not bodies:
            self.report({"ERROR"}, "celhull: select a mesh object (not only a hull) to re-bake")
            return {"CANCELLED"}
        made = 0
        for body in bodies:
            try:
                made += len(rebake.rebake(context, body, settings.width, tuple(settings.color), binary))
            except rebake.RebakeError as e:
                self.report({"ERROR"}, f"celhull: {body.name}: {e}")
                return {"CANCELLED"}
        self.report({"INFO"}, f"celhull: re-baked {len(bodies)} object(s), {made} hull object(s)")
        return {"FINISHED"}


class CELHULL_PT_sidebar(bpy.types.Panel):
    """The celhull tab of the 3D viewport's sidebar."""

    bl_label = "celhull outlines"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "celhull"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.celhull
        hulls = outline.outlined_objects(context.scene.objects)
        layout.label(text=f"{len(hulls)} object(s) with outlines")
        col = layout.column(align=True)
        col.prop(settings, "show")
        col.prop(settings, "cast_shadows")
        row = layout.row(align=True)
        row.operator(CELHULL_OT_select_hulls.bl_idname)
        row.operator(CELHULL_OT_setup.bl_idname, text="Set Up")
        box = layout.box()
        box.label(text="Re-bake")
        box.prop(settings, "width")
        box.prop(settings, "color")
        box.operator(CELHULL_OT_rebake.bl_idname)
        prefs = preferences()
        if rebake.celhull_module() is None and rebake.find_celhull(prefs.celhull_path if prefs else "") is None:
            box.label(text="celhull not found: set it in the preferences", icon="ERROR")


class CELHULL_PT_gltf_import(bpy.types.Panel):
    """celhull's option in the glTF importer's file browser."""

    bl_space_type = "FILE_BROWSER"
    bl_region_type = "TOOL_PROPS"
    bl_label = "celhull outlines"
    bl_parent_id = "FILE_PT_operator"

    @classmethod
    def poll(cls, context):
        op = context.space_data.active_operator
        return op is not None and op.bl_idname == "IMPORT_SCENE_OT_gltf"

    def draw(self, context):
        prefs = preferences()
        if prefs is not None:
            self.layout.prop(prefs, "setup_on_import", text="Set up outlines")


_CLASSES = (
    CelhullPreferences,
    CelhullSceneSettings,
    CELHULL_OT_setup,
    CELHULL_OT_select_hulls,
    CELHULL_OT_rebake,
    CELHULL_PT_sidebar,
)


def register():
    """Registers the classes and the scene settings."""
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.celhull = PointerProperty(type=CelhullSceneSettings)


def unregister():
    """Unregisters what register() registered."""
    del bpy.types.Scene.celhull
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
