"""celhull: bake inverted-hull cel outlines into glTF, GLB, VRM and OBJ assets, losslessly.

The same bake as the ``celhull`` command line, in process, from the Rust library::

    import celhull
    entry = celhull.bake("hero.glb", "build/hero.glb", width_frac=0.004, color="#202020")
    glb = celhull.bake_bytes(open("prop.glb", "rb").read(), name="prop.glb", hull_as="mesh")
    report = celhull.batch(["assets/"], "build/outlined", suffix=".outlined")

Options are the command line's long names with underscores (``celhull.OPTIONS`` lists them
with their help). Bad input raises :class:`celhull.Error` and writes nothing; a bad option is
a ``TypeError`` or ``ValueError`` that names it. Bakes release the GIL, so threads bake in
parallel.
"""

import warnings as _warnings

from ._celhull import OPTIONS, Error, __version__, bake, batch, check_options, inspect, plan, report, strip
from ._celhull import bake_bytes as _bake_bytes

__all__ = ["Error", "OPTIONS", "__version__", "bake", "bake_bytes", "batch", "check_options", "inspect", "plan", "report", "strip"]


def bake_bytes(data, name="model.glb", **options):
    """Bake a model held in memory and return the baked GLB bytes.

    The bytes are those ``celhull bake NAME -o x.glb`` writes for a file ``name`` holding
    ``data`` (GLB, glTF JSON, or OBJ when ``name`` ends in ``.obj``). ``name`` anchors relative
    URIs and names the model in errors. The bake's warnings are issued as ``UserWarning``s.
    Takes the keyword arguments of :func:`bake` but ``force``.
    """
    glb, entry = _bake_bytes(data, name, **options)
    for w in entry.get("warnings", []):
        _warnings.warn(w, UserWarning, stacklevel=2)
    return glb
