"""Fixtures of the celhull Python tests: the CLI to compare with, the bundled samples, the corpus.

CELHULL_BIN names the celhull binary (default: the debug build under CARGO_TARGET_DIR or
target/); CELHULL_MODELS the shared corpus (tests/run-all.sh and .ci/run set both).
"""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
ASSETS = ROOT / "assets"
#: A few corpus models of each kind: GLB, glTF with a .bin and images, quantized, OBJ, VRM.
CORPUS_MODELS = [
    "Fox/Fox.glb",
    "AnimatedMorphCube/AnimatedMorphCube.gltf",
    "CesiumMilkTruckQuantized/CesiumMilkTruckQuantized.gltf",
    "obj_Suzanne/suzanne.obj",
    "MToonUVAnimationTest/VRMC_materials_mtoon_UV_Animation_Test.vrm",
]


def celhull_bin():
    if os.environ.get("CELHULL_BIN"):
        return pathlib.Path(os.environ["CELHULL_BIN"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target")
    return target / "debug" / "celhull"


@pytest.fixture(scope="session")
def cli():
    """Runs the celhull binary with the given arguments (no config file is read); returns the
    completed process."""
    binary = celhull_bin()
    if not binary.is_file():
        pytest.fail(f"no celhull binary at {binary}: build it (cargo build -p celhull) or set CELHULL_BIN")

    def run(*args, check=True):
        args = [str(a) for a in args]
        if args and args[0] in ("bake", "check") and "--config" not in args:
            args.insert(1, "--no-config")
        r = subprocess.run([str(binary), *args], capture_output=True, text=True)
        if check and r.returncode != 0:
            raise AssertionError(f"celhull {' '.join(args)} exited {r.returncode}: {r.stderr}")
        return r

    return run


def samples():
    """Every model of assets/."""
    return sorted(p for p in ASSETS.iterdir() if p.suffix in (".glb", ".gltf", ".obj", ".vrm"))


def corpus():
    """The shared corpus folder. Missing: a loud message, and a failure when CI is set."""
    value = os.environ.get("CELHULL_MODELS")
    if value and (pathlib.Path(value) / "MODELS.md").is_file():
        return pathlib.Path(value)
    message = (
        f"\n*** CORPUS NOT FOUND: CELHULL_MODELS={value!r} does not point at the shared models "
        "(a folder with MODELS.md); the corpus tests are NOT being run. ***\n"
    )
    print(message)
    if os.environ.get("CI"):
        pytest.fail(message)
    pytest.skip(message)


def corpus_model(relative):
    path = corpus() / relative
    assert path.is_file(), f"the corpus lacks {relative}"
    return path
