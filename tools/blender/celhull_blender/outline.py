"""Makes celhull's baked outlines look right in every Blender render engine.

celhull marks what it adds in glTF `extras`, which Blender's importer keeps as custom properties:
outline materials (`celhull.role == "outline"`), hull meshes (`"hull"`) and, with `--hull-as mesh`,
hull nodes (`"hull-node"`, their own objects). The inverted hull needs its near side culled; what
each engine honours differs, so each gets its own answer:

- Eevee (and Material Preview) culls per material (`use_backface_culling`, set by the importer
  from `doubleSided: false`). The material also clips what faces away, so it stays right if
  culling is turned off.
- Cycles ignores culling: the material shows the outline colour only to camera rays hitting a
  front face of the hull (Geometry > Backfacing, Light Path > Is Camera Ray) and is transparent
  to everything else, so shadow and bounce rays leaving the body pass through its hull.
  Hull objects are also invisible to every ray but camera rays (object ray visibility).
- Workbench (Solid) honours no per-material culling at all. In the viewport the outline
  material is fully transparent there (viewport display alpha 0, which Solid mode's Material
  colour honours), so there is no black shell. In final renders (F12, any engine) a Geometry
  Nodes modifier culls the hull for the scene camera on the CPU (the same face test the GPU
  does) and gives the faces that face it a twin material that Workbench draws opaque, so
  Workbench renders show the outline too.
- Shadows: outline materials cast none (Eevee Legacy shadow mode; Eevee Next transparent
  shadows through the same node tree) and hull objects have shadow ray visibility off.
"""

import bpy

from . import compat

#: Name of the Geometry Nodes group that culls and hides hulls.
GROUP_NAME = "celhull outline"
#: Version of what this module builds; older setups are rebuilt.
SETUP_VERSION = 1
#: Name of the material that hidden hull faces get (and culled ones, when hulls cast no shadow).
HIDDEN_NAME = "celhull hidden"
#: Name of the material that culled hull faces get when hulls cast shadows.
SHADOW_ONLY_NAME = "celhull hidden (casts shadows)"
#: Custom property this add-on keeps on what it builds.
PROP = "celhull_blender"

_GROUP_INPUTS = (
    ("NodeSocketGeometry", "Geometry"),
    ("NodeSocketMaterial", "Outline"),
    ("NodeSocketMaterial", "Render outline"),
    ("NodeSocketMaterial", "Hidden"),
    ("NodeSocketMaterial", "Culled"),
    ("NodeSocketObject", "Camera"),
    ("NodeSocketBool", "Orthographic"),
    ("NodeSocketBool", "Show"),
    ("NodeSocketBool", "Single-sided"),
)


# ------------------------------------------------------------------ recognising celhull data
def role(idblock):
    """celhull's role of an ID block (material, mesh, object) from its extras, or None."""
    if idblock is None:
        return None
    mark = idblock.get("celhull")
    if mark is None or not hasattr(mark, "get"):
        return None
    value = mark.get("role")
    return value if isinstance(value, str) else None


def is_outline_material(mat):
    """True for an outline material celhull baked (not one of this add-on's twins)."""
    return mat is not None and role(mat) == "outline"


def is_hull_object(obj):
    """True for an object that is only a hull (a file baked with --hull-as mesh, or a rebake)."""
    if obj is None or obj.type != "MESH":
        return False
    return role(obj) == "hull-node" or role(obj.data) == "hull"


def outline_materials_of(obj):
    """The outline materials in an object's material slots (in slot order, no repeats)."""
    if obj is None or obj.type != "MESH":
        return []
    found = []
    for slot in obj.material_slots:
        if is_outline_material(slot.material) and slot.material not in found:
            found.append(slot.material)
    return found


def outlined_objects(objects):
    """The mesh objects among objects that carry an outline material (bodies or hull objects)."""
    return [o for o in objects if outline_materials_of(o)]


# ------------------------------------------------------------------ colours
def srgb_to_linear(c):
    """One sRGB channel (0..1) to linear."""
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def linear_to_srgb(c):
    """One linear channel (0..1) to sRGB."""
    c = max(0.0, min(1.0, c))
    return c * 12.92 if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055


def outline_color(mat):
    """The linear RGB colour of an outline material: its extras' #RRGGBB, else what we stored,
    else its viewport colour (the importer sets that to baseColorFactor)."""
    ours = mat.get(PROP)
    if ours is not None and "color" in ours:
        return tuple(ours["color"])[:3]
    mark = mat.get("celhull")
    text = mark.get("color") if mark is not None and hasattr(mark, "get") else None
    if isinstance(text, str) and len(text) == 7 and text.startswith("#"):
        try:
            return tuple(srgb_to_linear(int(text[i:i + 2], 16) / 255) for i in (1, 3, 5))
        except ValueError:
            pass
    return tuple(mat.diffuse_color)[:3]


def hex_color(linear):
    """#RRGGBB (sRGB) of a linear RGB colour, as celhull's --color takes it."""
    return "#" + "".join(f"{round(linear_to_srgb(c) * 255):02x}" for c in linear[:3])


# ------------------------------------------------------------------ materials
def _outline_tree(mat, color, cast, single_sided=True, camera=True):
    """(Re)builds an outline material's nodes, one tree per engine (Material Output targets):
    the outline colour, unlit, to camera rays that meet a front face of the hull, and
    transparent to everything else, except shadows when the hull casts them.

    Shadows are seen from opposite ends: a Cycles shadow ray runs from the shaded point to the
    light, so the hull blocks it where the ray enters the hull from outside (a back face), and
    rays leaving the body, which start inside its hull, always pass; Eevee's shadow maps look
    from the light, so the hull's faces that face the light (its front faces, beyond the body
    from the light) cast, and the side between the light and the body does not.
    """
    mat.use_nodes = True
    nt = mat.node_tree
    # A cut-out outline (celhull's MASK hull of an alpha-cut body): the nodes that give its
    # alpha (the importer's texture, UV map and texture transform) are kept, and the outline
    # shows only where that alpha reaches the cutoff.
    alpha = _cutout_alpha(nt)
    keep = _upstream(alpha.node) if alpha is not None else set()
    for node in list(nt.nodes):
        if node not in keep:
            nt.nodes.remove(node)
    geometry = nt.nodes.new("ShaderNodeNewGeometry")
    geometry.location = (-600, 200)
    light_path = nt.nodes.new("ShaderNodeLightPath")
    light_path.location = (-600, -100)
    shadows = nt.nodes.new("ShaderNodeValue")
    shadows.name = shadows.label = "celhull cast shadows"
    shadows.location = (-600, -450)
    shadows.outputs[0].default_value = 1.0 if cast else 0.0
    transparent = nt.nodes.new("ShaderNodeBsdfTransparent")
    transparent.location = (300, 250)
    emission = nt.nodes.new("ShaderNodeEmission")
    emission.location = (300, 100)
    emission.inputs["Color"].default_value = (*color, 1.0)
    emission.inputs["Strength"].default_value = 1.0

    def math(op, a, b, x, y):
        node = nt.nodes.new("ShaderNodeMath")
        node.operation = op
        node.location = (x, y)
        for sock, src in ((node.inputs[0], a), (node.inputs[1], b)):
            if isinstance(src, float):
                sock.default_value = src
            else:
                nt.links.new(sock, src)
        return node.outputs[0]

    backfacing = geometry.outputs["Backfacing"]
    # a double-sided outline material (never celhull's) shows both sides, as the file says
    front = math("SUBTRACT", 1.0, backfacing if single_sided else 0.0, -350, 250)
    if alpha is not None:
        cut = nt.nodes.new("ShaderNodeMath")
        cut.name = cut.label = CUTOUT_NODE
        cut.operation = "GREATER_THAN"
        cut.location = (-600, 450)
        nt.links.new(cut.inputs[0], alpha)
        # the importer's alpha clip threshold (glTF alphaCutoff); a texel exactly at it is kept
        cut.inputs[1].default_value = getattr(mat, "alpha_threshold", 0.5) - 1e-4
        front = math("MULTIPLY", front, cut.outputs[0], -350, 400)
    seen = math("MULTIPLY", light_path.outputs["Is Camera Ray"] if camera else 0.0, front, -150, 250)
    casting = math("MULTIPLY", light_path.outputs["Is Shadow Ray"], shadows.outputs[0], -350, -250)
    for y, target, blocks in ((0, "CYCLES", backfacing), (-500, "EEVEE", front)):
        shadow = math("MULTIPLY", casting, blocks, -150, y - 150)
        fac = math("MAXIMUM", seen, shadow, 50, y)
        mix = nt.nodes.new("ShaderNodeMixShader")
        mix.label = OWN_MIX_LABEL
        mix.location = (500, y)
        nt.links.new(mix.inputs["Fac"], fac)
        nt.links.new(mix.inputs[1], transparent.outputs[0])
        nt.links.new(mix.inputs[2], emission.outputs[0])
        out = nt.nodes.new("ShaderNodeOutputMaterial")
        out.target = target
        out.location = (700, y)
        nt.links.new(out.inputs["Surface"], mix.outputs[0])


#: Name of the node of a cut-out outline material that compares its alpha with the cutoff.
CUTOUT_NODE = "celhull cutout"

#: Label of this add-on's own mix nodes, which a second setup must not take for the importer's
#: alpha (it would keep the first setup's tree, shadow switch included).
OWN_MIX_LABEL = "celhull outline"


def _cutout_alpha(nt):
    """The socket that gives a cut-out outline material's alpha, or None: what the importer
    feeds into an unlit tree's transparency mix (or a Principled BSDF's Alpha), or what this
    add-on compared with the cutoff when it set the material up before."""
    ours = nt.nodes.get(CUTOUT_NODE)
    if ours is not None and ours.inputs[0].is_linked:
        return ours.inputs[0].links[0].from_socket
    for node in nt.nodes:
        if node.bl_idname == "ShaderNodeMixShader" and node.inputs["Fac"].is_linked:
            a = node.inputs[1]
            fac = node.inputs["Fac"].links[0].from_socket
            # (the unlit tree's other mix is by Light Path: Is Camera Ray)
            if node.label == OWN_MIX_LABEL:
                continue
            if a.is_linked and a.links[0].from_node.bl_idname == "ShaderNodeBsdfTransparent" and fac.node.bl_idname != "ShaderNodeLightPath":
                return fac
    for node in nt.nodes:
        if node.bl_idname == "ShaderNodeBsdfPrincipled" and node.inputs["Alpha"].is_linked:
            return node.inputs["Alpha"].links[0].from_socket
    return None


def _upstream(node):
    """A node and every node that feeds it."""
    seen = set()
    todo = [node]
    while todo:
        n = todo.pop()
        if n in seen:
            continue
        seen.add(n)
        for sock in n.inputs:
            for link in sock.links:
                todo.append(link.from_node)
    return seen


def _material_settings(mat, color, viewport_alpha, cast, single_sided=True):
    mat.use_backface_culling = single_sided
    compat.set_clipped(mat)
    compat.set_material_shadows(mat, cast)
    # Workbench (Solid mode and Workbench renders) draws the viewport display colour
    mat.diffuse_color = (*color, viewport_alpha)
    mat.metallic = 0.0
    mat.roughness = 1.0
    mat.specular_intensity = 0.0


def _hidden_material():
    mat = bpy.data.materials.get(HIDDEN_NAME)
    if mat is not None and mat.get(PROP, {}).get("role") == "hidden" and mat[PROP].get("version") == SETUP_VERSION:
        return mat
    if mat is None or mat.get(PROP, {}).get("role") != "hidden":
        mat = bpy.data.materials.new(HIDDEN_NAME)
    mat[PROP] = {"role": "hidden", "version": SETUP_VERSION}
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    transparent = nt.nodes.new("ShaderNodeBsdfTransparent")
    transparent.location = (-200, 0)
    nt.links.new(out.inputs["Surface"], transparent.outputs[0])
    _material_settings(mat, (0.0, 0.0, 0.0), 0.0, False)
    return mat


def _shadow_only_material():
    """For culled hull faces when hulls cast shadows: seen by no camera, but casting the shadow
    those faces cast in the viewport (Eevee's shadow mode; Cycles' shadow rays entering the hull)."""
    mat = bpy.data.materials.get(SHADOW_ONLY_NAME)
    if mat is not None and mat.get(PROP, {}).get("role") == "shadow-only" and mat[PROP].get("version") == SETUP_VERSION:
        return mat
    if mat is None or mat.get(PROP, {}).get("role") != "shadow-only":
        mat = bpy.data.materials.new(SHADOW_ONLY_NAME)
    mat[PROP] = {"role": "shadow-only", "version": SETUP_VERSION}
    _outline_tree(mat, (0.0, 0.0, 0.0), True, True, camera=False)
    _material_settings(mat, (0.0, 0.0, 0.0), 0.0, True)
    return mat


def _render_twin(mat):
    """The twin of an outline material that final renders use for the hull faces facing the
    camera: the same nodes, drawn opaque by Workbench."""
    twin = None
    ours = mat.get(PROP)
    name = ours.get("render_twin") if ours is not None else None
    if isinstance(name, str):
        twin = bpy.data.materials.get(name)
    if twin is None or twin.get(PROP, {}).get("role") != "render-twin":
        # a copy, so that a cut-out outline's alpha nodes come with it
        twin = mat.copy()
        twin.name = f"{mat.name} (render)"
        for key in list(twin.keys()):
            del twin[key]
        twin[PROP] = {"role": "render-twin"}
    return twin


def setup_material(mat, cast=None):
    """Builds an outline material and its render twin for every engine; returns the twin."""
    color = outline_color(mat)
    ours = mat.get(PROP)
    if cast is None:
        cast = bool(ours.get("cast_shadows", False)) if ours is not None else False
    # the importer culls what the file calls single-sided (doubleSided false): remembered from
    # the first setup, which sets culling itself
    single = bool(ours.get("single_sided", True)) if ours is not None else mat.use_backface_culling
    twin = _render_twin(mat)
    mat[PROP] = {"version": SETUP_VERSION, "color": list(color), "cast_shadows": cast, "render_twin": twin.name, "single_sided": single}
    for m, alpha in ((mat, 0.0), (twin, 1.0)):
        _outline_tree(m, color, cast, single)
        _material_settings(m, color, alpha, cast, single)
    return twin


def is_single_sided(mat):
    """Whether an outline material is single-sided (as celhull makes them), after setup."""
    ours = mat.get(PROP)
    return bool(ours.get("single_sided", True)) if ours is not None else mat.use_backface_culling


# ------------------------------------------------------------------ geometry nodes
def _group():
    group = bpy.data.node_groups.get(GROUP_NAME)
    if group is not None and group.bl_idname == "GeometryNodeTree" and group.get(PROP, {}).get("version") == SETUP_VERSION:
        return group
    if group is None or group.bl_idname != "GeometryNodeTree":
        group = bpy.data.node_groups.new(GROUP_NAME, "GeometryNodeTree")
    else:
        group.nodes.clear()
    _build_group(group)
    group[PROP] = {"version": SETUP_VERSION}
    return group


def _build_group(g):
    """Culling and hiding of the faces that carry the Outline material.

    Viewport: unchanged (Eevee culls them, Cycles' material hides them, Solid draws the outline
    material transparent), unless Show is off. Final render: faces whose front faces the camera
    (the hull's far side, the outline) get Render outline, the others Culled (invisible, casting
    shadows or not); all get Hidden when Show is off. Only materials change, never the topology,
    so the body keeps its custom normals.
    """
    if not (hasattr(g, "interface") and len(g.interface.items_tree)) and not (hasattr(g, "inputs") and len(g.inputs)):
        for kind, name in _GROUP_INPUTS:
            compat.new_group_socket(g, "INPUT", kind, name)
        compat.new_group_socket(g, "OUTPUT", "NodeSocketGeometry", "Geometry")
    n = g.nodes
    link = g.links.new
    gin = n.new("NodeGroupInput")
    gin.location = (-1200, 0)
    gout = n.new("NodeGroupOutput")
    gout.location = (800, 0)

    def out(name):
        return next(s for s in gin.outputs if s.name == name)

    def node(kind, x, y, **props):
        nd = n.new(kind)
        nd.location = (x, y)
        for k, v in props.items():
            setattr(nd, k, v)
        return nd

    def boolean(op, a, b, x, y):
        nd = node("FunctionNodeBooleanMath", x, y, operation=op)
        link(nd.inputs[0], a)
        if b is not None:
            link(nd.inputs[1], b)
        return nd.outputs[0]

    selection = node("GeometryNodeMaterialSelection", -900, 300)
    link(selection.inputs["Material"], out("Outline"))
    viewport = node("GeometryNodeIsViewport", -900, 150)
    camera = node("GeometryNodeObjectInfo", -900, -100, transform_space="RELATIVE")
    link(camera.inputs["Object"], out("Camera"))
    position = node("GeometryNodeInputPosition", -900, -350)
    normal = node("GeometryNodeInputNormal", -900, -450)

    # view vector in the object's own space: face centre minus camera (perspective), or the
    # camera's forward axis (orthographic); the sign test is invariant under the object's
    # transform, so it matches the GPU's culling of this object
    persp = node("ShaderNodeVectorMath", -650, -300, operation="SUBTRACT")
    link(persp.inputs[0], position.outputs["Position"])
    link(persp.inputs[1], camera.outputs["Location"])
    rotation = camera.outputs["Rotation"]
    if rotation.type == "ROTATION" and hasattr(bpy.types, "FunctionNodeRotateVector"):
        # 4.1+: Object Info gives a rotation socket, turned by Rotate Vector
        forward = node("FunctionNodeRotateVector", -650, -500)
    else:
        forward = node("ShaderNodeVectorRotate", -650, -500, rotation_type="EULER_XYZ")
    forward.inputs["Vector"].default_value = (0.0, 0.0, -1.0)
    link(forward.inputs["Rotation"], rotation)
    not_ortho = node("ShaderNodeMath", -650, -650, operation="SUBTRACT")
    not_ortho.inputs[0].default_value = 1.0
    link(not_ortho.inputs[1], out("Orthographic"))
    persp_part = node("ShaderNodeVectorMath", -450, -300, operation="SCALE")
    link(persp_part.inputs[0], persp.outputs[0])
    link(persp_part.inputs["Scale"], not_ortho.outputs[0])
    ortho_part = node("ShaderNodeVectorMath", -450, -500, operation="SCALE")
    link(ortho_part.inputs[0], forward.outputs[0])
    link(ortho_part.inputs["Scale"], out("Orthographic"))
    view = node("ShaderNodeVectorMath", -250, -400, operation="ADD")
    link(view.inputs[0], persp_part.outputs[0])
    link(view.inputs[1], ortho_part.outputs[0])
    dot = node("ShaderNodeVectorMath", -50, -400, operation="DOT_PRODUCT")
    link(dot.inputs[0], normal.outputs["Normal"])
    link(dot.inputs[1], view.outputs[0])
    facing = node("FunctionNodeCompare", 150, -400, data_type="FLOAT", operation="LESS_THAN")
    link(facing.inputs[0], next(s for s in dot.outputs if s.name == "Value"))
    facing.inputs[1].default_value = 0.0
    facing_out = facing.outputs[0]

    render = boolean("NOT", viewport.outputs[0], None, -650, 150)
    shown = out("Show")
    hidden_by_user = boolean("NOT", shown, None, -650, 0)
    away = boolean("NOT", facing_out, None, 300, -300)
    # a double-sided outline material (never celhull's) is drawn as the file says: both sides
    culled = boolean("AND", boolean("AND", render, out("Single-sided"), 300, -150), away, 450, -200)
    sel = selection.outputs[0]
    hide = boolean("AND", sel, hidden_by_user, 750, 0)
    cull = boolean("AND", boolean("AND", sel, shown, 600, -200), culled, 750, -200)
    kept = boolean("AND", render, boolean("NOT", culled, None, 450, -350), 600, -350)
    keep = boolean("AND", boolean("AND", sel, shown, 600, -450), kept, 750, -450)

    geometry = out("Geometry")
    for x, (selected, material) in enumerate(((hide, "Hidden"), (cull, "Culled"), (keep, "Render outline"))):
        setter = node("GeometryNodeSetMaterial", 950 + 200 * x, 100)
        link(setter.inputs["Geometry"], geometry)
        link(setter.inputs["Selection"], selected)
        link(setter.inputs["Material"], out(material))
        geometry = setter.outputs[0]
    gout.location = (1600, 100)
    link(gout.inputs[0], geometry)



def _inputs(group):
    return dict(compat.group_inputs(group))


def _modifier_for(obj, mat, group):
    ids = _inputs(group)
    for mod in obj.modifiers:
        if mod.type == "NODES" and mod.node_group == group and mod.get(ids["Outline"]) == mat:
            return mod
    mod = obj.modifiers.new(GROUP_NAME, "NODES")
    mod.node_group = group
    return mod


def outline_modifiers(obj):
    """The add-on's Geometry Nodes modifiers on an object."""
    group = bpy.data.node_groups.get(GROUP_NAME)
    if group is None:
        return []
    return [m for m in obj.modifiers if m.type == "NODES" and m.node_group == group]


def _set_input(mod, ids, name, value):
    key = ids[name]
    if isinstance(value, bool):
        # 3.x stores modifier booleans as ints; compare in that form to avoid needless updates
        if mod.get(key) is not None and bool(mod.get(key)) == value:
            return False
    elif mod.get(key) == value:
        return False
    mod[key] = value
    return True


def point_at_camera(scene, objects=None):
    """Makes every outline modifier cull for the scene's camera (called before each render)."""
    cam = scene.camera
    ortho = bool(cam is not None and cam.type == "CAMERA" and cam.data.type == "ORTHO")
    group = bpy.data.node_groups.get(GROUP_NAME)
    if group is None:
        return
    ids = _inputs(group)
    for obj in objects if objects is not None else scene.objects:
        mods = outline_modifiers(obj)
        for mod in mods:
            _set_input(mod, ids, "Camera", cam)
            _set_input(mod, ids, "Orthographic", ortho)
        if mods:
            # evaluated again whether or not the inputs changed: the same camera may have moved
            # since the last evaluation, and a cull for where it was shows no outline
            obj.update_tag()


def _replaced_in_renders(scene):
    """The outline materials that no face of this scene keeps in a final render: every object
    that has one in a slot has an enabled (show_render) outline modifier for it, which gives its
    faces the render twin, Culled or Hidden instead."""
    group = bpy.data.node_groups.get(GROUP_NAME)
    if group is None:
        return []
    ids = _inputs(group)
    replaced, kept = set(), set()
    for obj in scene.objects:
        for mat in outline_materials_of(obj):
            if any(m.show_render and m.get(ids["Outline"]) == mat for m in outline_modifiers(obj)):
                replaced.add(mat)
            else:
                kept.add(mat)
    return sorted(replaced - kept, key=lambda m: m.name)


def opaque_for_render(scene):
    """Makes the outline materials that final renders replace opaque in Workbench until
    restore_after_render (called before each render).

    Their Workbench alpha is 0 so that Solid mode draws no shell; a final render draws none of
    their faces (the modifier gave them other materials), but Blender 3.4's Workbench render,
    given an object whose material slots hold such a fully transparent material beside the
    opaque render twin, now and then draws none of the twin's faces, though the render's own
    depsgraph has every hull face on the right material: 62 of 1,200 Solid renders of a
    session that moves the camera between renders lost an object's outline
    (tools/blender/tests/solid_cameras.py); with the unused material opaque, none of 4,000."""
    done = []
    for mat in _replaced_in_renders(scene):
        color = tuple(mat.diffuse_color)
        if color[3] < 1.0:
            mat[_VIEWPORT_ALPHA] = color[3]
            mat.diffuse_color = (*color[:3], 1.0)
            done.append(mat)
    return done


#: Custom property holding an outline material's viewport alpha while a render runs.
_VIEWPORT_ALPHA = "celhull_blender_viewport_alpha"


def restore_after_render():
    """Gives the outline materials opaque_for_render changed their viewport alpha back."""
    for mat in bpy.data.materials:
        alpha = mat.get(_VIEWPORT_ALPHA)
        if alpha is not None:
            del mat[_VIEWPORT_ALPHA]
            mat.diffuse_color = (*tuple(mat.diffuse_color)[:3], float(alpha))


# ------------------------------------------------------------------ objects
def _hull_object_settings(obj, cast):
    # Cycles (and Eevee Next): seen by the camera, by no other ray, casting no shadow
    for attr in ("visible_diffuse", "visible_glossy", "visible_transmission", "visible_volume_scatter"):
        if hasattr(obj, attr):
            setattr(obj, attr, False)
    if hasattr(obj, "visible_shadow"):
        obj.visible_shadow = cast
    # Workbench: no shadow, and invisible in Solid mode's Object colour
    obj.display.show_shadows = cast
    obj.color = (0.0, 0.0, 0.0, 0.0)


def _casts(mat):
    ours = mat.get(PROP)
    return bool(ours.get("cast_shadows", False)) if ours is not None else False


def setup(objects, scene, show=True):
    """Sets up the outlines of the given objects (idempotent; show None keeps what each shows).
    Returns (materials, objects, hull objects) counts of what was set up."""
    group = None
    hidden = None
    mats = {}
    done = []
    hulls = 0
    for obj in outlined_objects(objects):
        if group is None:
            group = _group()
            hidden = _hidden_material()
        for mat in outline_materials_of(obj):
            if mat not in mats:
                mats[mat] = setup_material(mat)
            mod = _modifier_for(obj, mat, group)
            ids = _inputs(group)
            mod[ids["Outline"]] = mat
            mod[ids["Render outline"]] = mats[mat]
            mod[ids["Hidden"]] = hidden
            mod[ids["Culled"]] = _shadow_only_material() if _casts(mat) else hidden
            if show is not None or mod.get(ids["Show"]) is None:
                _set_input(mod, ids, "Show", True if show is None else show)
            _set_input(mod, ids, "Single-sided", is_single_sided(mat))
        if is_hull_object(obj):
            hulls += 1
            _hull_object_settings(obj, any(_casts(m) for m in outline_materials_of(obj)))
        obj.update_tag()
        done.append(obj)
    if done:
        point_at_camera(scene, done)
    return len(mats), len(done), hulls


def set_shown(objects, show):
    """Shows or hides the outlines of the given objects, in every engine."""
    group = bpy.data.node_groups.get(GROUP_NAME)
    if group is None:
        return 0
    ids = _inputs(group)
    n = 0
    for obj in objects:
        for mod in outline_modifiers(obj):
            if _set_input(mod, ids, "Show", show):
                obj.update_tag()
            n += 1
    return n


def set_cast_shadows(objects, cast):
    """Lets the hulls of the given objects cast shadows or not (every engine)."""
    mats = set()
    objs = outlined_objects(objects)
    for obj in objs:
        mats.update(outline_materials_of(obj))
    for mat in mats:
        setup_material(mat, cast)
    # the culled faces of final renders, and hull objects' shadow ray visibility, follow
    setup(objs, bpy.context.scene, None)
    return len(mats)

