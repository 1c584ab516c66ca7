"""examples/ray_bake.py on local Ray clusters against `celhull bake SRC --out-dir OUT`: the same
files, byte for byte, and the same report. Needs Ray (`pip install ray`); run by the "Ray" step
of tests/run-all.sh, apart from the package's own tests."""

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap

import pytest

from conftest import ASSETS, CORPUS_MODELS, corpus_model, samples
from test_celhull import entry_without_times, files_under

import celhull

if os.environ.get("CI"):
    import ray  # noqa: F401 - CI installs it: a missing Ray fails there instead of skipping
else:
    pytest.importorskip("ray")

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "examples", "ray_bake.py")


@pytest.fixture(scope="module")
def src(tmp_path_factory):
    """A folder of corpus models (each with the files it refers to) and the bundled samples,
    in nested folders, and one broken file."""
    root = tmp_path_factory.mktemp("ray") / "src"
    for i, relative in enumerate(CORPUS_MODELS):
        model = corpus_model(relative)
        shutil.copytree(model.parent, root / f"corpus{i % 2}" / model.parent.name)
    for model in samples():
        dest = root / "samples" / model.suffix[1:]
        dest.mkdir(parents=True, exist_ok=True)
        shutil.copy(model, dest)
        if model.suffix == ".obj":
            for mtl in ASSETS.glob("*.mtl"):
                shutil.copy(mtl, dest)
    (root / "broken.glb").write_bytes(b"glTF\x02\x00\x00\x00")
    return root


def ray_bake(*args):
    r = subprocess.run([sys.executable, EXAMPLE, *[str(a) for a in args]], capture_output=True, text=True, timeout=600)
    return r


def test_ray_matches_the_cli_batch(cli, src, tmp_path):
    out_ray, out_cli = tmp_path / "ray", tmp_path / "cli"
    flags = ["--width-frac", "0.004", "--color", "#1a1020"]
    r = cli("bake", src, "--out-dir", out_cli, "-q", "--report", tmp_path / "cli.json", *flags, check=False)
    assert r.returncode == 1, r.stderr  # the broken file
    r = ray_bake(src, out_ray, "--files-per-task", "3", "--report", tmp_path / "ray.json", "--set", "width_frac=0.004", "--set", "color=#1a1020", "-q")
    assert r.returncode == 1, f"ray_bake.py exited {r.returncode}: {r.stderr[-3000:]}"
    assert "broken.glb" in r.stderr
    got, want = files_under(out_ray), files_under(out_cli)
    assert sorted(got) == sorted(want), "the Ray run wrote other files than the CLI"
    differ = [name for name in want if got[name] != want[name]]
    assert not differ, f"not byte-identical to the CLI batch: {differ}"
    assert len(want) > len(CORPUS_MODELS)

    ray_report = json.loads((tmp_path / "ray.json").read_text())
    cli_report = json.loads((tmp_path / "cli.json").read_text())
    assert (ray_report["schema"], ray_report["schema_version"]) == ("celhull-report", 1)
    assert len(ray_report["files"]) == len(cli_report["files"])
    for a, b in zip(ray_report["files"], cli_report["files"]):
        b["output"] = b["output"].replace(str(out_cli), str(out_ray))
        assert entry_without_times(a) == entry_without_times(b)
    keep = ("files", "baked", "up_to_date", "failed", "triangles_in", "triangles_added", "bytes_in", "bytes_out")
    assert {k: ray_report["summary"][k] for k in keep} == {k: cli_report["summary"][k] for k in keep}
    assert ray_report["summary"]["workers"] == 2


def test_ray_joins_a_running_cluster_and_skips_what_is_current(src, tmp_path):
    out = tmp_path / "out"
    celhull.batch([src], out)  # the outputs exist and are current
    # A cluster owned by a process of this test: it goes when the process ends (no `ray stop`,
    # which would end every Ray on the machine).
    head = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent("""
            import sys, ray
            ray.init(num_cpus=2, include_dashboard=False)
            print(ray.get_runtime_context().gcs_address, flush=True)
            sys.stdin.read()
        """)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
    )
    try:
        address = ""
        for line in head.stdout:
            if re.fullmatch(r"[0-9.]+:[0-9]+", line.strip()):
                address = line.strip()
                break
        assert address, "the test's Ray cluster did not start"
        r = ray_bake(src, out, "--address", address, "--report", tmp_path / "again.json", "-q")
        assert r.returncode == 1, r.stderr[-3000:]
        report = json.loads((tmp_path / "again.json").read_text())
        statuses = {f["status"] for f in report["files"] if not f["input"].endswith("broken.glb")}
        assert statuses == {"up-to-date"}, statuses
        assert report["summary"]["failed"] == 1
    finally:
        head.stdin.close()
        head.wait(timeout=120)


def test_bad_options_fail_before_any_task(src, tmp_path):
    r = ray_bake(src, tmp_path / "out", "--set", "widht=0.01", "-q")
    assert r.returncode == 2 and "widht" in r.stderr, r.stderr[-2000:]
    assert not (tmp_path / "out").exists()
