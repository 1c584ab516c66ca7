#!/usr/bin/env python3
"""Bake every model under SRC into OUT on a Ray cluster, as `celhull bake SRC --out-dir OUT`.

    python ray_bake.py SRC OUT [--address ADDR] [--files-per-task N] [--report FILE]
                       [--suffix S] [--config FILE] [--force] [--set KEY=VALUE ...]

The driver lists the jobs with `celhull.plan` (the CLI's own expansion: the same outputs, in
the same order), sends them out as Ray tasks of N files each, and merges the tasks' per-file
report entries into one report with `celhull.report` (schema `celhull-report`, as `--report`
writes). Each output is a pure function of its input and options, so it is byte-identical to
the CLI's whatever node baked it; each write is atomic (temporary file + rename), so a task
that dies and is retried leaves no partial output.

Without --address it starts a local cluster (`--num-cpus`, no dashboard); with it, it joins a
running one (`ray start --head` on the head node, `ray start --address HEAD:6379` on the
workers). SRC, OUT and the config must be at the same paths on every node (a shared file
system), and every node needs the celhull package (`pip install tools/python`).

A file that cannot be baked is `failed` with celhull's one-line message; a task that Ray could
not run to the end (its worker or node died, `--max-retries` times) makes each of its files
`failed` with "FILE: the Ray task failed: ...". A retried task re-bakes only what is not current
yet: files whose output it had already written show as `up-to-date`. Exit status: 0, or 1 when
any file failed.
"""

import argparse
import json
import os
import sys
import time


def parse_value(text):
    """A --set value: JSON when it reads as JSON (0.01, true), else the text itself (#1a1020)."""
    try:
        return json.loads(text)
    except ValueError:
        return text


def bake_chunk(pairs, options, force, config):
    """Bake each (input, output) pair; returns their report entries, in order (runs on a Ray
    worker)."""
    import celhull

    entries = []
    for src, dst in pairs:
        try:
            entries.append(celhull.bake(src, dst, force=force, config=config, **options))
        except celhull.Error as e:
            entries.append(e.report)
    return entries


def failed_entry(src, dst, why):
    """The report entry of a file whose task never came back."""
    return {
        "input": src, "output": dst, "status": "failed", "error": f"{src}: the Ray task failed: {why}",
        "meshes": None, "hulls": None, "triangles_in": None, "triangles_added": None, "vertices_added": None,
        "width": None, "bytes_in": 0, "bytes_out": 0, "ms": 0.0, "warnings": [], "options_digest": None, "cache_key": None,
    }


def first_line(error):
    lines = str(error).strip().splitlines()
    return lines[-1] if lines else type(error).__name__


def run(src, out, address=None, files_per_task=1, suffix=None, config=None, force=False, options=None, num_cpus=2, max_retries=3, quiet=False):
    """Bake SRC into OUT on Ray; returns the merged report (a dict)."""
    import celhull
    import ray

    options = dict(options or {})
    # Bad options fail here, once, not in every task.
    celhull.check_options(config=config, **options)
    # A caller that has connected already (a benchmark, a notebook) keeps its connection.
    own = not ray.is_initialized()
    if own and address:
        ray.init(address=address, include_dashboard=False, log_to_driver=not quiet)
    elif own:
        ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=not quiet)
    try:
        start = time.perf_counter()
        pairs = celhull.plan([src], out, suffix=suffix)
        workers = int(ray.cluster_resources().get("CPU", 1))
        # One core per task: a worker's bake then runs on one thread (rayon), as many tasks
        # at once as the cluster has CPUs.
        task = ray.remote(num_cpus=1, max_retries=max_retries)(bake_chunk).options(runtime_env={"env_vars": {"RAYON_NUM_THREADS": "1"}})
        config = os.path.abspath(config) if config else None
        chunks = [pairs[i : i + files_per_task] for i in range(0, len(pairs), files_per_task)]
        refs = [task.remote(chunk, options, force, config) for chunk in chunks]
        entries = []
        for chunk, ref in zip(chunks, refs):
            try:
                entries.extend(ray.get(ref))
            except Exception as e:  # noqa: BLE001 - a lost task: its files fail, the others go on
                entries.extend(failed_entry(s, d, first_line(e)) for s, d in chunk)
        ms = (time.perf_counter() - start) * 1e3
        return celhull.report(entries, ms=ms, workers=workers)
    finally:
        if own:
            ray.shutdown()


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("src", help="a folder of models (or one model, or a glob)")
    p.add_argument("out", help="the output folder (SRC's tree is mirrored)")
    p.add_argument("--address", help="join this running Ray cluster (default: start a local one)")
    p.add_argument("--num-cpus", type=int, default=2, help="CPUs of the local cluster (default 2)")
    p.add_argument("--files-per-task", type=int, default=1, help="files baked by one Ray task (default 1)")
    p.add_argument("--max-retries", type=int, default=3, help="reruns of a task whose worker died (default 3)")
    p.add_argument("--suffix", help="insert S before each output's extension")
    p.add_argument("--config", help="a celhull.toml (at the same path on every node)")
    p.add_argument("--force", action="store_true", help="bake even what is up to date")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a bake option (celhull.OPTIONS), e.g. width_frac=0.004")
    p.add_argument("--report", help="write the merged report (JSON) here")
    p.add_argument("-q", "--quiet", action="store_true")
    args = p.parse_args(argv)
    if args.files_per_task < 1:
        p.error("--files-per-task must be at least 1")
    options = {}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep:
            p.error(f"--set {item}: expected KEY=VALUE")
        options[key.replace("-", "_")] = parse_value(value)

    import celhull

    try:
        report = run(args.src, args.out, args.address, args.files_per_task, args.suffix, args.config, args.force, options, args.num_cpus, args.max_retries, args.quiet)
    except (celhull.Error, TypeError, ValueError) as e:
        print(f"ray_bake: error: {e}", file=sys.stderr)
        return 2
    if args.report:
        os.makedirs(os.path.dirname(os.path.abspath(args.report)), exist_ok=True)
        with open(args.report, "w") as f:
            json.dump(report, f, indent=2)
            f.write("\n")
    s = report["summary"]
    for f in report["files"]:
        if f["status"] == "failed":
            print(f"ray_bake: error: {f['error']}", file=sys.stderr)
    if not args.quiet:
        print(f"{s['files']} files: {s['baked']} baked, {s['up_to_date']} up to date, {s['failed']} failed in {s['ms'] / 1e3:.2f} s on {s['workers']} CPUs", file=sys.stderr)
    return 1 if s["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
