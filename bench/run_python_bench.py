#!/usr/bin/env python3
"""The Python package against the C++ it binds, in one run on one machine:

  1. bake: reliefdf.bake_file, and reliefdf.bake(numpy) + Volume.write, against `reliefdf bake` of
     the same 1024x1024 image into 64 slices (best of --repeat each);
  2. trace: Tracer.trace rays/s against reliefdf_bench_tracer's trace_batch on all threads, same map,
     same bake, the same number of random rays over the same 80-degree cone.

Batch baking (the CLI batch and reliefdf.dask.bake_many against 16 CLI processes) is
bench/run_batch_bench.py's; run it with the same Python to get the Dask column.

Run it with a Python that has the package installed, e.g. the venv scripts/test_python.sh makes:
    build/python-venv/bin/python bench/run_python_bench.py [--build build] [--repeat 3]
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

import reliefdf

sys.path.insert(0, str(Path(__file__).resolve().parent))
import machine_info  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "data"


def best_of(repeat, run):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return min(times)


def interleaved_best(repeat, runs):
    """The best time of each run over `repeat` rounds, each round running every one in turn, so that
    the machine's changing load falls on all of them alike."""
    best = [float("inf")] * len(runs)
    for _ in range(repeat):
        for i, run in enumerate(runs):
            best[i] = min(best[i], best_of(1, run))
    return best


def bake_rows(cli, work, repeat):
    """1024^2 x 64, variant donnelly (the default): seconds of each path, best of `repeat`."""
    with Image.open(DATA / "rocks.png") as image:
        big = image.resize((1024, 1024), Image.BICUBIC)
    png = work / "rocks1024.png"
    big.save(png)
    with Image.open(png) as image:
        samples = np.array(image)
    assert samples.dtype == np.uint16 and samples.shape == (1024, 1024)
    out = work / "bake.exr"
    # --force / force=True: the output of the previous round is up to date, and would be skipped.
    paths = [
        lambda: subprocess.run([cli, "bake", png, "-o", out, "--slices", "64", "-q", "--force"], check=True),
        lambda: reliefdf.bake_file(png, out, slices=64, force=True),
        lambda: reliefdf.bake(samples, slices=64).write(out),
    ]
    return interleaved_best(repeat, paths)


def random_rays(n, size, max_angle_deg, seed=7):
    rng = np.random.default_rng(seed)
    entries = rng.uniform(0, size, (n, 2))
    cos_theta = rng.uniform(np.cos(np.radians(max_angle_deg)), 1.0, n)
    phi = rng.uniform(0, 2 * np.pi, n)
    sin_theta = np.sqrt(1 - cos_theta**2)
    return entries, np.stack([sin_theta * np.cos(phi), sin_theta * np.sin(phi), cos_theta], axis=1)


def trace_rows(bench_tracer, rays, repeat):
    """Mrays/s per variant: (C++ trace_batch on all threads, Tracer.trace), and bench_tracer's output."""
    out = subprocess.run([bench_tracer, "--rays", str(rays)], check=True, capture_output=True, text=True).stdout
    threads = str(machine_info.usable_cores())
    cpp = {}
    for line in out.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 6 and cells[1] == threads:
            cpp[cells[0]] = float(cells[2])
    # bench_tracer's bake: 256^2 rocks, 16 slices, depth 16, both variants and 8 cone bins (4 sectors).
    with Image.open(DATA / "rocks.png") as image:
        samples = np.array(image)
    tracer = reliefdf.Tracer(reliefdf.bake(samples, slices=16, variant="both", cones=8, cone_sectors=4))
    entries, directions = random_rays(rays, 256, 80)
    rows = {}
    for variant, mrays in cpp.items():
        seconds = best_of(repeat, lambda: tracer.trace(entries, directions, variant=variant))
        rows[variant] = (mrays, rays / seconds / 1e6)
    return rows, out


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", type=Path, default=ROOT / "build")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--rays", type=int, default=1000000)
    args = parser.parse_args()
    cli = str(args.build / "cli" / "reliefdf")
    bench_tracer = str(args.build / "bench" / "reliefdf_bench_tracer")

    print(f"CPU: {machine_info.cpu_model()}, {machine_info.usable_cores()} usable cores; load average "
          f"{machine_info.load_average()}; reliefdf {machine_info.git_revision()}; Python {sys.version.split()[0]}, "
          f"numpy {np.__version__}")
    print(f"command: {Path(sys.executable).name} bench/run_python_bench.py --repeat {args.repeat} --rays {args.rays}\n")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        t_cli, t_file, t_numpy = bake_rows(cli, work, args.repeat)
        print("| bake 1024²×64 (donnelly), best of %d | seconds | / CLI |\n|---|---|---|" % args.repeat)
        print(f"| `reliefdf bake` (CLI) | {t_cli:.2f} | 1.00 |")
        print(f"| `reliefdf.bake_file` | {t_file:.2f} | {t_file / t_cli:.3f} |")
        print(f"| `reliefdf.bake(numpy)` + `Volume.write` | {t_numpy:.2f} | {t_numpy / t_cli:.3f} |\n")

        rows, _ = trace_rows(bench_tracer, args.rays, args.repeat)
        print(f"| trace {args.rays} random rays, 256² rocks, all threads | C++ trace_batch Mrays/s | Tracer.trace Mrays/s | Python / C++ |")
        print("|---|---|---|---|")
        for variant, (cpp, py) in rows.items():
            print(f"| {variant} | {cpp:.2f} | {py:.2f} | {py / cpp:.2f} |")
        print()


if __name__ == "__main__":
    main()
