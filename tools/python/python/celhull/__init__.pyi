"""Type stubs of the celhull package (the extension module ``celhull._celhull``)."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

_Path = Union[str, "os.PathLike[str]"]
_Option = Union[float, int, str, bool, None]

__version__: str
#: Every bake option the keyword arguments take, by name, with its help text.
OPTIONS: Dict[str, str]

class Error(Exception):
    """Bad input or an output that could not be written (the command line's one-line message)."""

    #: The file's report entry, for a failed bake.
    report: Dict[str, Any]

def bake(
    input: _Path,
    output: _Path,
    *,
    config: Optional[_Path] = ...,
    force: bool = ...,
    allow_external: bool = ...,
    exclude_material: Sequence[str] = ...,
    exclude_mesh: Sequence[str] = ...,
    **options: _Option,
) -> Dict[str, Any]:
    """Bake ``input`` into ``output``; returns the file's entry of the ``--report`` JSON."""

def bake_bytes(
    data: Union[bytes, bytearray],
    name: _Path = ...,
    *,
    config: Optional[_Path] = ...,
    allow_external: bool = ...,
    exclude_material: Sequence[str] = ...,
    exclude_mesh: Sequence[str] = ...,
    **options: _Option,
) -> bytes:
    """Bake a model held in memory; returns the baked GLB."""

def strip(input: _Path, output: _Path, *, allow_external: bool = ...) -> Dict[str, int]:
    """Remove everything celhull added; returns what was removed."""

def inspect(path: _Path, *, allow_external: bool = ...) -> Dict[str, Any]:
    """What is in a model, as ``celhull inspect PATH --json``."""

def batch(
    inputs: Union[_Path, Sequence[_Path]],
    out_dir: _Path,
    config: Optional[_Path] = ...,
    suffix: Optional[str] = ...,
    force: bool = ...,
    threads: Optional[int] = ...,
    *,
    allow_external: bool = ...,
    exclude_material: Sequence[str] = ...,
    exclude_mesh: Sequence[str] = ...,
    **options: _Option,
) -> Dict[str, Any]:
    """Bake many files into ``out_dir``; returns the ``--report`` JSON."""

def plan(inputs: Union[_Path, Sequence[_Path]], out_dir: _Path, suffix: Optional[str] = ...) -> List[Tuple[str, str]]:
    """The (input, output) pairs ``batch`` would bake, in its order."""

def report(files: Sequence[Dict[str, Any]], ms: float = ..., workers: int = ...) -> Dict[str, Any]:
    """A ``--report`` object over file entries baked apart."""

def check_options(
    *,
    config: Optional[_Path] = ...,
    exclude_material: Sequence[str] = ...,
    exclude_mesh: Sequence[str] = ...,
    **options: _Option,
) -> None:
    """Check bake options as ``bake`` would, baking nothing."""
