#!/usr/bin/env python3
"""Benchmarks reliefdf's Donnelly bake against public CPU Euclidean distance transforms, in one run.

For each case (tile size N x N, D slices, relief depth R = N/16) and each height map, it
  1. runs build/bench/reliefdf_bench_donnelly with all threads and with 1 thread, which times
     reliefdf::bake_donnelly alone (best of --repeat) and writes the voxelised solid;
  2. loads that solid and times, in this process, edt.edt (seung-lab's multi-threaded EDT, the
     fastest public CPU EDT we know of) with parallel=1 and parallel=<all cores> (best of --repeat),
     and scipy.ndimage.distance_transform_edt once (abandoned after --scipy-limit seconds).

Timed regions, kept alike on purpose: for reliefdf only the bake_donnelly call (building the height
map, the voxelisation and the file IO are outside it); for edt and scipy only the library call (the
voxelisation is done by the C++ bench and the file read is outside it). Both include allocating
their output, which each library does itself.

The two sides do not solve the same problem: edt/scipy compute distances between voxel centres on
the voxelised solid (non-periodic: black_border=False extends the border outward), reliefdf bounds
the distance to the triangulated surface and wraps at the tile seams. The boundary handling does
not favour either in speed; see bench/README.md for the caveats.
"""
from __future__ import annotations

import argparse
import importlib.metadata
import json
import multiprocessing
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine_info import cpu_model, git_revision, load_average, usable_cores  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_EXE = ROOT / "build" / "bench" / "reliefdf_bench_donnelly"
CASES = [(256, 16), (512, 32), (1024, 64)]  # (N, D); R = N/16, so R/D = 1 texel per slice
QUICK_CASES = CASES[:2]
ALL_MAPS = ["bricks", "rocks", "studs", "dunes"]


def stale_build(exe: Path) -> bool:
    """True if a source the bench is built from is newer than its binary: the numbers would not be the
    tree's (the bench is a plain executable; nothing rebuilds it on the way here)."""
    sources = [f for d in ("bake", "runtime") for f in (ROOT / d).rglob("*") if f.suffix in (".cpp", ".h")]
    sources += [ROOT / "data" / "sample_maps.h", ROOT / "bench" / "bench_donnelly.cpp"]
    return any(f.stat().st_mtime > exe.stat().st_mtime for f in sources)


def check_edt_axes() -> None:
    """edt's anisotropy follows the numpy axes of a C-order array ((z, y, x) for our (D, H, W)); prove it
    against scipy on a small anisotropic case, so that a changed edt API cannot go unnoticed."""
    import edt
    import scipy.ndimage

    a = np.ones((6, 10, 14), dtype=np.uint8)
    a[0, 0, 0] = a[5, 9, 3] = 0
    spacing = (0.37, 1.0, 2.5)
    got = edt.edt(a, anisotropy=spacing, black_border=False, parallel=1)
    want = scipy.ndimage.distance_transform_edt(a, sampling=spacing)
    if not np.allclose(got, want, rtol=1e-5, atol=1e-5):
        sys.exit("error: edt.edt(anisotropy=...) does not follow the numpy axis order any more; fix the bench")


# Passed to every reliefdf_bench_donnelly run (e.g. --lateral-subdivision S), set from the command line.
EXTRA_BENCH_ARGS: list[str] = []


def run_reliefdf(exe: Path, size: int, slices: int, map_name: str, threads: int, repeat: int,
                 solid: Path | None) -> dict:
    cmd = [str(exe), "--size", str(size), "--slices", str(slices), "--map", map_name,
           "--threads", str(threads), "--repeat", str(repeat)] + EXTRA_BENCH_ARGS
    if solid is not None:
        cmd += ["--write-solid", str(solid)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"error: {' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.strip()}")
    if proc.stderr.strip():
        print(proc.stderr.strip(), file=sys.stderr)
    return json.loads(proc.stdout)


def best_time(fn, repeat: int) -> tuple[float, list[float]]:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        t1 = time.perf_counter()
        # Freed after the clock stops, as the C++ bench frees each volume outside its timed region.
        del out
        times.append(t1 - t0)
    return min(times), times


def _scipy_child(free: np.ndarray, sampling: tuple, conn) -> None:
    import scipy.ndimage

    t0 = time.perf_counter()
    out = scipy.ndimage.distance_transform_edt(free, sampling=sampling)
    conn.send(time.perf_counter() - t0)
    del out


def time_scipy(free: np.ndarray, sampling: tuple, limit: float) -> float | None:
    """One scipy run in a forked child (it inherits `free` copy-on-write), so that a run past `limit`
    seconds can be stopped: scipy's C loop does not return to Python until it is done. None = stopped."""
    ctx = multiprocessing.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_scipy_child, args=(free, sampling, child))
    proc.start()
    child.close()
    if not parent.poll(limit):
        proc.terminate()
        proc.join()
        return None
    try:
        elapsed = parent.recv()
    except EOFError:  # the child died before reporting (out of memory, say)
        elapsed = None
    proc.join()
    if elapsed is None:
        sys.exit(f"error: scipy.ndimage.distance_transform_edt failed in its child (exit {proc.exitcode})")
    return elapsed


def mvox(voxels: int, seconds: float | None) -> float | None:
    return None if seconds is None else voxels / seconds / 1e6


def run_case(exe: Path, size: int, slices: int, map_name: str, repeat: int, cores: int, scipy_limit: float,
             workdir: Path) -> dict:
    import edt

    solid_path = workdir / f"solid_{map_name}_{size}_{slices}.u8"
    rd_all = run_reliefdf(exe, size, slices, map_name, 0, repeat, solid_path)
    rd_one = run_reliefdf(exe, size, slices, map_name, 1, repeat, None)
    if not rd_all.get("solid_matches_bake", False):
        print(f"warning: {map_name} {size}: the solid written differs from the bake's zero set", file=sys.stderr)

    depth = rd_all["depth"]
    free = np.fromfile(solid_path, dtype=np.uint8)
    solid_path.unlink()
    if free.size != slices * size * size:
        sys.exit(f"error: {solid_path} holds {free.size} voxels, expected {slices * size * size}")
    free = free.reshape(slices, size, size)  # z-major: (D, H, W), index (k*H + j)*W + i
    spacing = (depth / slices, 1.0, 1.0)  # slice thickness R/D along z; texels across
    voxels = free.size

    edt_times = {}
    for parallel in sorted({cores, 1}, reverse=True):
        edt_times[parallel] = best_time(
            lambda: edt.edt(free, anisotropy=spacing, black_border=False, parallel=parallel), repeat)
    scipy_s = time_scipy(free, spacing, scipy_limit)

    edt_all_s, edt_one_s = edt_times[cores][0], edt_times[1][0]
    rel_all, rel_one = rd_all["mvox_per_s"], rd_one["mvox_per_s"]
    edt_best = max(mvox(voxels, edt_all_s), mvox(voxels, edt_one_s))
    return {
        "map": map_name, "size": size, "slices": slices, "depth": depth, "voxels": voxels,
        "solid_fraction": rd_all.get("solid_voxels", 0) / voxels,
        "solid_matches_bake": rd_all.get("solid_matches_bake"),
        "reliefdf": {"threads_all": rd_all["threads"], "all": rd_all, "one": rd_one,
                     "mvox_per_s_all": rel_all, "mvox_per_s_one": rel_one},
        "edt": {"parallel_all": cores,
                "best_s_all": edt_all_s, "times_s_all": edt_times[cores][1],
                "best_s_one": edt_one_s, "times_s_one": edt_times[1][1],
                "mvox_per_s_all": mvox(voxels, edt_all_s), "mvox_per_s_one": mvox(voxels, edt_one_s)},
        "scipy": {"seconds": scipy_s, "limit_s": scipy_limit, "skipped": scipy_s is None,
                  "mvox_per_s": mvox(voxels, scipy_s)},
        "ratio_reliefdf_all_over_edt_best": rel_all / edt_best,
    }


def format_table(results: list[dict], cores: int, scipy_limit: float) -> str:
    head = (f"| map | size | reliefdf Mvox/s ({cores} thr / 1 thr) | edt Mvox/s (parallel={cores} / 1) "
            f"| scipy Mvox/s | reliefdf({cores} thr) / edt(best) |")
    lines = [head, "|---|---|---:|---:|---:|---:|"]
    for r in results:
        s = r["scipy"]["mvox_per_s"]
        scipy_cell = f"{s:.1f}" if s is not None else f"skipped (> {scipy_limit:g} s)"
        lines.append(
            f"| {r['map']} | {r['size']}²×{r['slices']} "
            f"| {r['reliefdf']['mvox_per_s_all']:.1f} / {r['reliefdf']['mvox_per_s_one']:.1f} "
            f"| {r['edt']['mvox_per_s_all']:.1f} / {r['edt']['mvox_per_s_one']:.1f} "
            f"| {scipy_cell} | {r['ratio_reliefdf_all_over_edt_best']:.2f} |")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--maps", default="rocks,bricks",
                    help=f"comma-separated maps ({', '.join(ALL_MAPS)} or image files); default rocks,bricks")
    ap.add_argument("--quick", action="store_true", help="only 256²×16 and 512²×32")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per measurement, best taken (default 3)")
    ap.add_argument("--scipy-limit", type=float, default=60.0,
                    help="stop a scipy run after this many seconds and report it skipped (default 60)")
    ap.add_argument("--bench-exe", type=Path, default=DEFAULT_EXE,
                    help=f"the C++ bench (default {DEFAULT_EXE.relative_to(ROOT)})")
    ap.add_argument("--json", type=Path, help="also write the results as JSON to this file")
    ap.add_argument("--lateral-subdivision", type=int,
                    help="reliefdf's site lattice S (default: the library's default)")
    ap.add_argument("--interpolate-slices", type=float,
                    help="reliefdf bounds every other slice from its neighbours when slices are at most this "
                         "thick, texels (default: the library's, 1; 0 = bake every slice)")
    args = ap.parse_args()
    if args.lateral_subdivision is not None:
        EXTRA_BENCH_ARGS.extend(["--lateral-subdivision", str(args.lateral_subdivision)])
    if args.interpolate_slices is not None:
        EXTRA_BENCH_ARGS.extend(["--interpolate-slices", str(args.interpolate_slices)])
    if args.repeat < 1:
        ap.error("--repeat must be at least 1")
    if not args.bench_exe.is_file():
        ap.error(f"{args.bench_exe} not found: build first (cmake -S . -B build -G Ninja && ninja -C build)")

    try:
        import edt  # noqa: F401
        import scipy  # noqa: F401
    except ImportError as e:
        sys.exit(f"error: {e}; install them with: pip install -r {Path(__file__).parent / 'requirements.txt'}")
    check_edt_axes()

    maps = [m for m in args.maps.split(",") if m]
    cases = QUICK_CASES if args.quick else CASES
    cores = usable_cores()
    info = {
        "cpu": cpu_model(), "cores": cores, "python": sys.version.split()[0],
        "edt": importlib.metadata.version("edt"), "scipy": importlib.metadata.version("scipy"),
        "numpy": np.__version__, "reliefdf": git_revision(), "repeat": args.repeat,
        "load_average_start": load_average(), "stale_build": stale_build(args.bench_exe),
    }
    print(f"# reliefdf Donnelly bake vs edt {info['edt']} and scipy {info['scipy']} (numpy {info['numpy']})")
    print(f"# CPU: {info['cpu']}, {cores} cores; reliefdf {info['reliefdf']}; load average at start {info['load_average_start']}")
    print(f"# Timed: bake_donnelly alone (reliefdf) / the library call alone (edt, scipy); voxelisation and IO excluded.")
    print(f"# reliefdf and edt: best of {args.repeat}; scipy: one run, skipped past {args.scipy_limit:g} s. R = N/16."
          + (f" reliefdf --lateral-subdivision {args.lateral_subdivision}." if args.lateral_subdivision else ""))
    print("# Boundaries: reliefdf wraps at the tile seams, edt/scipy do not (black_border=False); neither is favoured in speed.")
    if info["stale_build"]:
        print(f"# WARNING: sources are newer than {args.bench_exe}: rebuild, or these numbers are not the tree's.")
    print(flush=True)

    results = []
    with tempfile.TemporaryDirectory(prefix="reliefdf-bench-") as tmp:
        for size, slices in cases:
            for map_name in maps:
                # Other work on the machine shows first in the all-thread columns; keep a trace per case.
                load = load_average()
                print(f"... {map_name} {size}²×{slices} (load average {load})", file=sys.stderr, flush=True)
                result = run_case(args.bench_exe, size, slices, map_name, args.repeat, cores, args.scipy_limit,
                                  Path(tmp))
                result["load_average_before"] = load
                results.append(result)
    info["load_average_end"] = load_average()

    table = format_table(results, cores, args.scipy_limit)
    print(table)
    print(f"\n# load average at end {info['load_average_end']}")
    if args.json:
        args.json.write_text(json.dumps({"info": info, "results": results, "table": table}, indent=2) + "\n",
                             encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
