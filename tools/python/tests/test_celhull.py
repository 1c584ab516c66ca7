"""The celhull Python package against the celhull command line: the same bytes for the same
input and options (in files and in memory), the same report, errors that name the file or the
option and write nothing, parallel bakes from threads, and batches."""

import json
import os
import re
import shutil
import threading
import time

import pytest

import celhull
from conftest import ASSETS, CORPUS_MODELS, corpus_model, samples

#: Option sets, as Python keyword arguments and as the command line's flags.
OPTION_SETS = [
    ({}, []),
    ({"width": 0.01, "color": "#1a1020"}, ["--width", "0.01", "--color", "#1a1020"]),
    ({"width_frac": 0.004, "hull_as": "mesh", "weighting": "area"}, ["--width-frac", "0.004", "--hull-as", "mesh", "--weighting", "area"]),
    (
        {"color": "auto", "stretch_edges": 0, "include_transparent": True, "max_width_frac_of_part": 0, "exclude_material": ["*glass*", "eye*"]},
        ["--color", "auto", "--stretch-edges", "0", "--include-transparent", "--max-width-frac-of-part", "0", "--exclude-material", "*glass*", "--exclude-material", "eye*"],
    ),
]
#: Report fields that say how long something took (they differ from run to run).
TIMES = ("ms",)


def entry_without_times(entry):
    return {k: v for k, v in entry.items() if k not in TIMES}


def files_under(folder):
    """Every file below folder, relative, with its bytes."""
    out = {}
    for dirpath, _, names in os.walk(folder):
        for n in names:
            p = os.path.join(dirpath, n)
            with open(p, "rb") as f:
                out[os.path.relpath(p, folder)] = f.read()
    return out


def read(path):
    with open(path, "rb") as f:
        return f.read()


# ------------------------------------------------------------------ the module itself
def test_version_is_the_crates(cli):
    assert re.fullmatch(r"\d+\.\d+\.\d+.*", celhull.__version__)
    assert cli("--version").stdout.split() == ["celhull", celhull.__version__]


def test_options_are_the_command_lines_flags(cli):
    help_text = cli("bake", "--help").stdout
    flags = set(re.findall(r"--([a-z][a-z-]*)", help_text))
    assert celhull.OPTIONS, "no options"
    for name, help_line in celhull.OPTIONS.items():
        assert name.replace("_", "-") in flags, f"{name} is no flag of celhull bake"
        assert help_line, name
    # every bake setting of the command line is an option here (the rest are batch controls)
    controls = {"output", "out-dir", "suffix", "in-place", "allow-external", "config", "no-config", "exclude-material", "exclude-mesh", "threads", "force", "dry-run", "report", "report-format", "quiet", "verbose", "help"}
    missing = {f for f in flags if f not in controls and f.replace("-", "_") not in celhull.OPTIONS}
    assert not missing, f"bake flags with no Python option: {missing}"


def test_docstrings_and_stubs():
    for fn in (celhull.bake, celhull.bake_bytes, celhull.batch, celhull.strip, celhull.inspect, celhull.plan, celhull.report, celhull.check_options):
        assert fn.__doc__ and len(fn.__doc__) > 40, fn
    package = os.path.dirname(celhull.__file__)
    assert os.path.isfile(os.path.join(package, "py.typed"))
    stubs = open(os.path.join(package, "__init__.pyi")).read()
    for name in celhull.__all__:
        assert name in stubs, f"{name} has no stub"


# ------------------------------------------------------------------ same bytes as the CLI
@pytest.mark.parametrize("options,flags", OPTION_SETS, ids=["defaults", "width-color", "mesh-area", "auto-excluded"])
@pytest.mark.parametrize("model", samples(), ids=lambda p: p.name)
def test_bake_matches_the_cli(cli, tmp_path, model, options, flags):
    by_cli = tmp_path / "cli" / (model.stem + ".glb")
    by_py = tmp_path / "py" / (model.stem + ".glb")
    report = tmp_path / "report.json"
    cli("bake", model, "-o", by_cli, "-q", "--report", report, *flags)
    entry = celhull.bake(str(model), str(by_py), **options)
    assert read(by_py) == read(by_cli), f"{model.name} {options}: the bytes differ from the CLI's"
    cli_entry = json.loads(report.read_text())["files"][0]
    cli_entry["output"] = str(by_py)
    assert entry_without_times(entry) == entry_without_times(cli_entry)
    assert entry["status"] == "baked"
    # again: current, nothing written
    before = os.stat(by_py).st_mtime_ns
    assert celhull.bake(model, by_py, **options)["status"] == "up-to-date"
    assert os.stat(by_py).st_mtime_ns == before
    assert celhull.bake(model, by_py, force=True, **options)["status"] == "baked"
    assert read(by_py) == read(by_cli)


@pytest.mark.parametrize("options,flags", OPTION_SETS[:2], ids=["defaults", "width-color"])
@pytest.mark.parametrize("model", samples(), ids=lambda p: p.name)
def test_bake_bytes_matches_the_cli(cli, tmp_path, model, options, flags):
    by_cli = tmp_path / (model.stem + ".glb")
    cli("bake", model, "-o", by_cli, "-q", *flags)
    # the name anchors the model's relative URIs (an OBJ's MTL file) and its cache key
    glb = celhull.bake_bytes(read(model), name=str(model), **options)
    assert isinstance(glb, bytes)
    assert glb == read(by_cli), f"{model.name}: bake_bytes differs from the CLI's output"
    assert celhull.bake_bytes(bytearray(read(model)), str(model), **options) == glb


@pytest.mark.parametrize("relative", CORPUS_MODELS)
def test_corpus_models_match_the_cli(cli, tmp_path, relative):
    model = corpus_model(relative)
    by_cli = tmp_path / "cli.glb"
    by_py = tmp_path / "py.glb"
    cli("bake", model, "-o", by_cli, "-q", "--width-frac", "0.003")
    celhull.bake(model, by_py, width_frac=0.003)
    assert read(by_py) == read(by_cli)
    assert celhull.bake_bytes(read(model), name=str(model), width_frac=0.003) == read(by_cli)
    # a .gltf output takes its .bin and images along, as the CLI's does
    cli("bake", model, "-o", tmp_path / "cli" / "out.gltf", "-q")
    celhull.bake(model, tmp_path / "py" / "out.gltf")
    assert files_under(tmp_path / "py") == files_under(tmp_path / "cli")


def test_strip_and_inspect_match_the_cli(cli, tmp_path):
    model = ASSETS / "robot.glb"
    baked = tmp_path / "robot.baked.glb"
    celhull.bake(model, baked, hull_as="mesh")
    assert celhull.inspect(baked) == json.loads(cli("inspect", baked, "--json").stdout)
    removed = celhull.strip(baked, tmp_path / "py.glb")
    cli("strip", baked, "-o", tmp_path / "cli.glb", "-q")
    assert read(tmp_path / "py.glb") == read(tmp_path / "cli.glb")
    assert set(removed) == {"primitives", "meshes", "materials", "bytes"}
    assert removed["meshes"] > 0 and removed["materials"] > 0
    stripped = tmp_path / "py.glb"
    assert celhull.inspect(stripped) == json.loads(cli("inspect", stripped, "--json").stdout)
    with pytest.raises(celhull.Error, match="no-such.glb"):
        celhull.inspect(tmp_path / "no-such.glb")
    with pytest.raises(celhull.Error, match="no-such.glb"):
        celhull.strip(tmp_path / "no-such.glb", tmp_path / "out" / "x.glb")
    assert_nothing_written(tmp_path / "out")


def test_config_rules_apply_as_in_the_cli(cli, tmp_path):
    config = tmp_path / "celhull.toml"
    config.write_text('width = 0.02\n[[rule]]\nmaterials = "eye*"\nexclude = true\n[[rule]]\nfiles = "*.glb"\ncolor = "#ff0000"\n')
    model = ASSETS / "robot.glb"
    cli("bake", model, "-o", tmp_path / "cli.glb", "-q", "--config", config, "--width", "0.01")
    entry = celhull.bake(model, tmp_path / "py.glb", config=config, width=0.01)
    assert read(tmp_path / "py.glb") == read(tmp_path / "cli.glb")
    assert entry["hulls"] == 3, "the eyes are excluded"


# ------------------------------------------------------------------ errors
def assert_nothing_written(folder):
    left = [p for p in folder.rglob("*")] if folder.exists() else []
    assert not left, f"written although it failed: {left}"


@pytest.mark.parametrize(
    "name,content",
    [("garbage.glb", b"glTF\x02\x00\x00\x00\xff\xff"), ("bad.gltf", b'{"asset": {"version": "2.0"}, "meshes": [{"primitives": [{"attributes": {"POSITION": 7}}]}]}'), ("empty.obj", b"v 1 2\nf 1 2 3\n")],
)
def test_bad_input_raises_the_cli_message_and_writes_nothing(cli, tmp_path, name, content):
    bad = tmp_path / name
    bad.write_bytes(content)
    out = tmp_path / "out"
    r = cli("bake", bad, "-o", out / "cli.glb", check=False)
    assert r.returncode == 1
    message = r.stderr.strip().removeprefix("celhull: error: ")
    with pytest.raises(celhull.Error) as e:
        celhull.bake(bad, out / "py.glb")
    assert str(e.value) == message
    assert str(bad) in str(e.value), "the message names the file"
    assert "\n" not in str(e.value)
    assert e.value.report["status"] == "failed" and e.value.report["error"] == message
    assert_nothing_written(out)
    with pytest.raises(celhull.Error) as e:
        celhull.bake_bytes(content, name=str(bad))
    assert str(e.value) == message


def test_missing_file_and_bad_output(tmp_path):
    with pytest.raises(celhull.Error, match="no-such.glb"):
        celhull.bake(tmp_path / "no-such.glb", tmp_path / "out" / "x.glb")
    with pytest.raises(celhull.Error, match=r"x\.fbx: output must end in \.glb"):
        celhull.bake(ASSETS / "robot.glb", tmp_path / "out" / "x.fbx")
    assert_nothing_written(tmp_path / "out")
    with pytest.raises(ValueError, match="the output is the input"):
        celhull.bake(ASSETS / "robot.glb", ASSETS / "robot.glb")
    with pytest.raises(celhull.Error, match="nope.toml"):
        celhull.bake(ASSETS / "robot.glb", tmp_path / "out" / "x.glb", config=tmp_path / "nope.toml")
    bad_config = tmp_path / "celhull.toml"
    bad_config.write_text("widht = 1\n")
    with pytest.raises(celhull.Error, match=r"celhull.toml:1:1: widht"):
        celhull.batch([ASSETS], tmp_path / "out", config=bad_config)
    assert_nothing_written(tmp_path / "out")


@pytest.mark.parametrize(
    "options,error,names",
    [
        ({"widht": 0.01}, TypeError, "widht"),
        ({"width_fraction": 0.01}, TypeError, "width_fraction"),
        ({"width": "wide"}, TypeError, "width"),
        ({"include_transparent": 1}, TypeError, "include_transparent"),
        ({"color": [0, 0, 0]}, TypeError, "color"),
        ({"width": -1.0}, ValueError, "width"),
        ({"width_frac": 0.0}, ValueError, "width_frac"),
        ({"width": float("nan")}, ValueError, "width"),
        ({"weld_epsilon": -1}, ValueError, "weld_epsilon"),
        ({"max_width_frac_of_part": -0.5}, ValueError, "max_width_frac_of_part"),
        ({"hull_as": "banana"}, ValueError, "hull_as"),
        ({"color": "red"}, ValueError, "color"),
        ({"width_channel": "x"}, ValueError, "width_channel"),
        ({"width": 0.01, "width_frac": 0.01}, ValueError, "width"),
        ({"exclude_material": ["["]}, ValueError, "exclude_material"),
    ],
)
def test_bad_options_name_the_option_and_write_nothing(tmp_path, options, error, names):
    out = tmp_path / "out"
    for call in (
        lambda: celhull.bake(ASSETS / "robot.glb", out / "robot.glb", **options),
        lambda: celhull.bake_bytes(read(ASSETS / "robot.glb"), **options),
        lambda: celhull.batch([ASSETS], out, **options),
        lambda: celhull.check_options(**options),
    ):
        with pytest.raises(error) as e:
            call()
        assert names in str(e.value), f"{e.value!r} does not name {names}"
        assert "--" not in str(e.value), f"{e.value!r} names a flag, not the Python option"
    assert_nothing_written(out)


def test_good_options_pass_the_check():
    assert celhull.check_options(width=0.01, color="#1a1020", hull_as="mesh", exclude_material=["Eye*"]) is None


def test_none_leaves_an_option_at_its_default(tmp_path):
    a = celhull.bake_bytes(read(ASSETS / "robot.glb"), "robot.glb", width=None, color=None)
    assert a == celhull.bake_bytes(read(ASSETS / "robot.glb"), "robot.glb")


# ------------------------------------------------------------------ threads
def test_two_threads_bake_at_once(cli, tmp_path):
    jobs = [(ASSETS / "knot.glb", {"width_frac": 0.004}), (ASSETS / "lid-in-bowl.glb", {"hull_as": "mesh"})]
    want = []
    for i, (model, options) in enumerate(jobs):
        flags = [f"--{k.replace('_', '-')}={v}" for k, v in options.items()]
        cli("bake", model, "-o", tmp_path / f"want{i}.glb", "-q", *flags)
        want.append(read(tmp_path / f"want{i}.glb"))
    rounds = 5
    spans = [[] for _ in jobs]
    got = [[] for _ in jobs]
    errors = []
    start = threading.Barrier(len(jobs))

    def work(i):
        model, options = jobs[i]
        data = read(model)
        try:
            start.wait()
            for r in range(rounds):
                t0 = time.perf_counter()
                if r % 2:
                    got[i].append(celhull.bake_bytes(data, str(model), **options))
                else:
                    out = tmp_path / f"t{i}" / f"{r}.glb"
                    celhull.bake(model, out, **options)
                    got[i].append(read(out))
                spans[i].append((t0, time.perf_counter()))
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(jobs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    for i in range(len(jobs)):
        assert all(g == want[i] for g in got[i]), f"thread {i}: a result differs from the CLI's"
    # Shown, never asserted (timings depend on the machine): how long the bakes ran at once.
    overlap = sum(max(0.0, min(a1, b1) - max(a0, b0)) for a0, a1 in spans[0] for b0, b1 in spans[1])
    busy = sum(b - a for a, b in spans[0])
    print(f"\ntwo threads: {overlap * 1e3:.1f} ms of thread 0's {busy * 1e3:.1f} ms of bakes ran while thread 1 baked")


# ------------------------------------------------------------------ batches
def make_tree(root):
    """assets/ copied into nested folders, with one bad file."""
    for i, model in enumerate(samples()):
        dest = root / f"set{i % 2}" / f"group{i % 3}"
        dest.mkdir(parents=True, exist_ok=True)
        shutil.copy(model, dest / model.name)
        if model.suffix == ".obj":
            for mtl in ASSETS.glob("*.mtl"):
                shutil.copy(mtl, dest / mtl.name)
    (root / "set0" / "broken.glb").write_bytes(b"glTF\x02\x00\x00\x00")


SCHEMA_FILE_FIELDS = {
    "input", "output", "status", "error", "meshes", "hulls", "triangles_in", "triangles_added", "vertices_added",
    "width", "bytes_in", "bytes_out", "ms", "warnings", "options_digest", "cache_key",
}
SUMMARY_FIELDS = {"files", "baked", "up_to_date", "failed", "triangles_in", "triangles_added", "bytes_in", "bytes_out", "ms", "workers", "peak_heap_bytes"}


def test_batch_report_and_up_to_date(cli, tmp_path):
    src = tmp_path / "src"
    make_tree(src)
    out_py, out_cli = tmp_path / "py", tmp_path / "cli"
    r = cli("bake", src, "--out-dir", out_cli, "--suffix", ".outlined", "-q", "--width-frac", "0.004", "--report", tmp_path / "r.json", check=False)
    assert r.returncode == 1, "the broken file fails the CLI's batch"
    report = celhull.batch([src], out_py, suffix=".outlined", threads=2, width_frac=0.004)
    assert (report["schema"], report["schema_version"], report["celhull_version"]) == ("celhull-report", 1, celhull.__version__)
    assert set(report["summary"]) == SUMMARY_FIELDS
    assert all(set(f) == SCHEMA_FILE_FIELDS for f in report["files"])
    statuses = {os.path.basename(f["input"]): f["status"] for f in report["files"]}
    assert statuses.pop("broken.glb") == "failed"
    assert set(statuses.values()) == {"baked"}
    broken = next(f for f in report["files"] if f["status"] == "failed")
    assert broken["error"].startswith(broken["input"]) and broken["output"] is not None
    s = report["summary"]
    assert (s["files"], s["baked"], s["failed"], s["up_to_date"], s["workers"]) == (len(statuses) + 1, len(statuses), 1, 0, 2)
    assert files_under(out_py) == files_under(out_cli), "the batch's outputs differ from the CLI's"
    cli_report = json.loads((tmp_path / "r.json").read_text())
    for a, b in zip(report["files"], cli_report["files"]):
        b["output"] = b["output"].replace(str(out_cli), str(out_py))
        assert entry_without_times(a) == entry_without_times(b)
    # plan() names the same pairs, in the same order
    assert celhull.plan([src], out_py, suffix=".outlined") == [(f["input"], f["output"]) for f in report["files"]]
    # report() sums file entries baked apart as the batch sums its own
    merged = celhull.report(report["files"], ms=s["ms"], workers=2)
    assert merged["summary"] == {**s, "peak_heap_bytes": None}
    # a second run: every good file up to date, nothing written
    stamps = {p: os.stat(p).st_mtime_ns for p in out_py.rglob("*")}
    again = celhull.batch(src, out_py, suffix=".outlined", width_frac=0.004)
    assert {f["status"] for f in again["files"] if not f["input"].endswith("broken.glb")} == {"up-to-date"}
    assert again["summary"]["up_to_date"] == len(statuses)
    assert stamps == {p: os.stat(p).st_mtime_ns for p in out_py.rglob("*")}
    # other options: baked again; force: baked again to the same bytes
    assert celhull.batch(src, out_py, suffix=".outlined", width_frac=0.005)["summary"]["baked"] == len(statuses)
    forced = celhull.batch(src, out_py, suffix=".outlined", force=True, width_frac=0.004)
    assert forced["summary"]["baked"] == len(statuses)
    assert files_under(out_py) == files_under(out_cli)


def test_batch_errors(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(celhull.Error, match="no .gltf, .glb, .obj or .vrm"):
        celhull.batch([tmp_path / "empty"], tmp_path / "out")
    with pytest.raises(celhull.Error, match="would both write"):
        celhull.batch([ASSETS / "robot.glb", tmp_path / "robot.glb"], tmp_path / "out")
    with pytest.raises(ValueError, match="threads"):
        celhull.batch([ASSETS], tmp_path / "out", threads=0)
    assert_nothing_written(tmp_path / "out")
