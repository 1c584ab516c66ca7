#!/usr/bin/env python3
"""Benchmark: ray_bake.py on a local Ray cluster against `celhull bake SRC --out-dir OUT`.

    python ray_bench.py --celhull target/release/celhull [--files 1000] [--work DIR]
                        [--num-cpus 2] [--files-per-task 1,10,100]

Generates FILES GLBs (the bundled samples of assets/, copied into nested folders
set0/group0/knot0000.glb ...), bakes them with the CLI batch (a fresh output folder, best of
3), with celhull.batch in process, and with ray_bake's tasks of N files each on one local
cluster (started once; its start is timed apart), and measures Ray's own cost per task with
no-op tasks. Every Ray output is checked byte-identical to the CLI's. Prints a Markdown table.
Timings, not assertions: run it on an otherwise idle machine, with the release builds of both
the CLI and the package.
"""

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
ASSETS = os.path.join(HERE, "..", "..", "..", "assets")

import ray_bake  # noqa: E402


def generate(src, files):
    models = sorted(f for f in os.listdir(ASSETS) if f.endswith(".glb"))
    total = 0
    for i in range(files):
        name = models[i % len(models)]
        folder = os.path.join(src, f"set{i // 100}", f"group{i // 10 % 10}")
        os.makedirs(folder, exist_ok=True)
        dest = os.path.join(folder, f"{name[:-4]}{i:04}.glb")
        shutil.copyfile(os.path.join(ASSETS, name), dest)
        total += os.path.getsize(dest)
    return total, len(models)


def tree(folder):
    out = {}
    for dirpath, _, names in os.walk(folder):
        for n in names:
            p = os.path.join(dirpath, n)
            with open(p, "rb") as f:
                out[os.path.relpath(p, folder)] = f.read()
    return out


def timed(fn, runs=3):
    """The best and the median wall time of `runs` calls of fn (each given its run number)."""
    times = []
    for r in range(runs):
        t0 = time.perf_counter()
        fn(r)
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--celhull", required=True, help="the celhull binary (release build)")
    p.add_argument("--files", type=int, default=1000)
    p.add_argument("--work", help="scratch folder (default: a temporary one, removed after)")
    p.add_argument("--num-cpus", type=int, default=2)
    p.add_argument("--files-per-task", default="1,10,100")
    p.add_argument("--runs", type=int, default=3)
    args = p.parse_args()

    import celhull
    import ray

    work = args.work or tempfile.mkdtemp(prefix="celhull-ray-bench-")
    src = os.path.join(work, "src")
    shutil.rmtree(src, ignore_errors=True)
    size, kinds = generate(src, args.files)
    print(f"{args.files} GLBs ({kinds} samples of assets/ copied into nested folders, {size / 2**20:.1f} MiB), {args.num_cpus} CPUs", file=sys.stderr)

    rows = []

    def out(name, r):
        folder = os.path.join(work, f"{name}{r}")
        shutil.rmtree(folder, ignore_errors=True)
        return folder

    cli_best, cli_median = timed(lambda r: subprocess.run([args.celhull, "bake", src, "--out-dir", out("cli", r), "-q", "--no-config"], check=True), args.runs)
    want = tree(os.path.join(work, "cli0"))
    rows.append(("CLI batch (`celhull bake SRC --out-dir OUT`)", cli_best, cli_median, "-"))
    best, median = timed(lambda r: celhull.batch([src], out("inproc", r)), args.runs)
    rows.append(("`celhull.batch` in process", best, median, "-"))

    t0 = time.perf_counter()
    ray.init(num_cpus=args.num_cpus, include_dashboard=False, log_to_driver=False)
    init = time.perf_counter() - t0
    try:
        # Warm-up: the workers of the tasks' runtime environment start on first use.
        ray_bake.run(src, out("warm", 0), files_per_task=max(1, args.files // (4 * args.num_cpus)), quiet=True)
        noop = ray.remote(num_cpus=1)(lambda: None)
        ray.get([noop.remote() for _ in range(200)])
        n = args.files
        t0 = time.perf_counter()
        ray.get([noop.remote() for _ in range(n)])
        per_task = (time.perf_counter() - t0) / n
        for chunk in [int(c) for c in args.files_per_task.split(",")]:
            reports = []

            def bake(r, chunk=chunk):
                reports.append(ray_bake.run(src, out(f"ray{chunk}-", r), files_per_task=chunk, quiet=True))

            best, median = timed(bake, args.runs)
            got = tree(os.path.join(work, f"ray{chunk}-0"))
            same = "yes" if got == want and all(r["summary"]["baked"] == args.files for r in reports) else "NO"
            tasks = -(-args.files // chunk)
            rows.append((f"Ray, {chunk} file(s) per task ({tasks} tasks)", best, median, same))
    finally:
        ray.shutdown()

    print("| run | best wall | median wall | files/s (best) | x CLI (best) | byte-identical to the CLI |")
    print("|---|---:|---:|---:|---:|---|")
    for name, best, median, same in rows:
        print(f"| {name} | {best:.2f} s | {median:.2f} s | {args.files / best:.0f} | {best / cli_best:.1f} | {same} |")
    print()
    print(f"Local cluster start (`ray.init(num_cpus={args.num_cpus})`): {init:.1f} s. Ray's cost per task (no-op tasks, {n} at once): {per_task * 1e3:.2f} ms.")
    if not args.work:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
