"""What differs between the Blender and numpy versions the add-on runs on.

Tried: Blender 3.4.1 (Debian 12). The 4.x branches follow the API changes documented for 4.0
(node-group interface), 4.2 (Eevee Next: surface render method, transparent shadows, object
shadow visibility) and are chosen by feature tests (hasattr), not by version numbers alone.
"""

import warnings

import bpy

# numpy 1.24 (Debian 12) removed the aliases np.bool, np.int, ... that Blender 3.4's glTF
# importer still uses: without them no glTF file imports at all.
_NUMPY_ALIASES = (
    ("bool", bool),
    ("int", int),
    ("float", float),
    ("complex", complex),
    ("object", object),
    ("str", str),
)


def restore_numpy_aliases():
    """Puts back numpy's removed scalar aliases (np.bool & co.); returns the names restored."""
    try:
        import numpy as np
    except ImportError:  # the importer needs numpy anyway; nothing to fix without it
        return []
    restored = []
    with warnings.catch_warnings():
        # numpy < 1.24 still has them, deprecated: reading them warns
        warnings.simplefilter("ignore")
        for name, kind in _NUMPY_ALIASES:
            if name not in np.__dict__:
                setattr(np, name, kind)
                restored.append(name)
    return restored


def new_group_socket(group, in_out, socket_type, name):
    """Adds an input or output socket to a node group (4.0 moved them into group.interface)."""
    if hasattr(group, "interface"):
        return group.interface.new_socket(name, in_out=in_out, socket_type=socket_type)
    sockets = group.inputs if in_out == "INPUT" else group.outputs
    return sockets.new(socket_type, name)


def group_inputs(group):
    """The input sockets of a node group, in order: [(name, identifier)]."""
    if hasattr(group, "interface"):
        return [
            (item.name, item.identifier)
            for item in group.interface.items_tree
            if item.item_type == "SOCKET" and item.in_out == "INPUT"
        ]
    return [(s.name, s.identifier) for s in group.inputs]


def set_material_shadows(mat, cast):
    """Makes an outline material cast shadows or not, in Eevee Legacy and Eevee Next. Casting,
    the shadow pass runs the material's node tree, which decides which faces cast."""
    if hasattr(mat, "shadow_method"):  # Eevee Legacy (up to 4.1)
        try:
            mat.shadow_method = "CLIP" if cast else "NONE"
        except (AttributeError, TypeError):
            pass
    # Eevee Next (4.2+) has no shadow mode: shadows evaluate the node tree when transparent
    # shadows are on, and the tree is transparent to shadows unless the hull casts them.
    if hasattr(mat, "use_transparent_shadow"):
        mat.use_transparent_shadow = True


def set_clipped(mat):
    """Lets a material's Transparent BSDF cut holes in Eevee (Legacy: alpha clip; Next: dithered)."""
    if hasattr(mat, "surface_render_method"):
        mat.surface_render_method = "DITHERED"
    elif hasattr(mat, "blend_method"):
        mat.blend_method = "CLIP"
