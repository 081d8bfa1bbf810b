#!/usr/bin/env python3
"""Batch baking of 16 sample-size maps: one `reliefdf bake --output-dir` against 16 separate CLI runs.

The 16 inputs are the four grey sample maps (data/bricks, dunes, rocks, studs; 256 x 256, 16-bit) as
stored, flipped, flopped and rotated by 180 degrees with oiiotool: 16 different files of one size.
Every method bakes all 16 into .exr files with the same flags, in a fresh directory each run; the
outputs of every method are checked to be byte-identical to the first's. Each method's wall time is
the median of --repeat runs, taken round-robin so that load on the machine falls on all of them; the
ratios are against the 16 processes run one after another, from the same run.

A method is a function (inputs, output directory, flags) -> None registered in METHODS. Run by a
Python with the reliefdf package and distributed (build/python-venv/bin/python after
scripts/test_python.sh), it also times reliefdf.dask.bake_many on a LocalCluster of 2 worker
processes (started before the runs, untimed).

usage: bench/run_batch_bench.py [--reliefdf PATH] [--repeat N] [--flags "..."] [--json PATH]
"""
from __future__ import annotations

import argparse
import json
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine_info import ROOT, cpu_model, git_revision, load_average, usable_cores  # noqa: E402

MAPS = ["bricks", "dunes", "rocks", "studs"]
ORIENTATIONS = {"": [], "-flip": ["--flip"], "-flop": ["--flop"], "-rot180": ["--rotate", "180"]}

RELIEFDF = str(ROOT / "build" / "cli" / "reliefdf")


def make_inputs(directory: Path) -> list[Path]:
    """The 16 input maps, written into `directory`."""
    inputs = []
    for name in MAPS:
        for suffix, operation in ORIENTATIONS.items():
            target = directory / f"{name}{suffix}.png"
            subprocess.run(["oiiotool", str(ROOT / "data" / f"{name}.png"), *operation, "-o", str(target)], check=True)
            inputs.append(target)
    return inputs


def cli_batch(inputs: list[Path], out: Path, flags: list[str]) -> None:
    """(a) One process: `reliefdf bake IN... --output-dir OUT --format exr`."""
    subprocess.run([RELIEFDF, "bake", *map(str, inputs), "--output-dir", str(out), "--format", "exr", "-q", *flags],
                   check=True)


def one_process(path: Path, out: Path, flags: list[str]) -> None:
    subprocess.run([RELIEFDF, "bake", str(path), "-o", str(out / f"{path.stem}.exr"), "-q", *flags], check=True)


def cli_processes(inputs: list[Path], out: Path, flags: list[str]) -> None:
    """(b) 16 separate `reliefdf bake IN -o OUT` processes, one after another (the baseline)."""
    for path in inputs:
        one_process(path, out, flags)


def cli_processes_two_at_a_time(inputs: list[Path], out: Path, flags: list[str]) -> None:
    """(c) The same 16 processes, two running at any time."""
    with ThreadPoolExecutor(max_workers=2) as pool:
        list(pool.map(lambda path: one_process(path, out, flags), inputs))


def bake_file_keywords(flags: list[str]) -> dict:
    """CLI bake flags as reliefdf.bake_file keywords: "--max-angle 60 --half" -> {"max_angle": 60, "half": True}."""
    keywords, i = {}, 0
    while i < len(flags):
        name = flags[i].lstrip("-").replace("-", "_")
        if i + 1 < len(flags) and not flags[i + 1].startswith("--"):
            text = flags[i + 1]
            try:
                value = int(text)
            except ValueError:
                try:
                    value = float(text)
                except ValueError:
                    value = tuple(map(int, text.lower().split("x"))) if name == "resize" else text
            keywords[name] = value
            i += 2
        else:
            keywords[name] = True
            i += 1
    return keywords


_dask_client = None


def dask_two_workers(inputs: list[Path], out: Path, flags: list[str]) -> None:
    """(d) reliefdf.dask.bake_many on a LocalCluster of 2 worker processes (1 thread each, threads=1
    per bake), started once before the first run and not timed."""
    import reliefdf.dask

    outcomes = reliefdf.dask.bake_many(inputs, [out / f"{p.stem}.exr" for p in inputs], client=_dask_client,
                                       threads=1, **bake_file_keywords(flags))
    if not all(o.ok for o in outcomes):
        sys.exit("dask: " + "; ".join(o.error for o in outcomes if not o.ok))


BASELINE = "16 processes, one after another"
METHODS = {
    "CLI batch, 1 process (--output-dir)": cli_batch,
    BASELINE: cli_processes,
    "16 processes, 2 at a time": cli_processes_two_at_a_time,
}
# With the Python package and distributed importable (e.g. build/python-venv/bin/python), Dask too.
try:
    import distributed
    import reliefdf.dask  # noqa: F401

    METHODS["Dask, 2 worker processes (reliefdf.dask.bake_many)"] = dask_two_workers
except ImportError:
    distributed = None


def outputs(directory: Path) -> dict[str, bytes]:
    return {path.name: path.read_bytes() for path in sorted(directory.glob("*.exr"))}


def main() -> None:
    global RELIEFDF
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reliefdf", default=RELIEFDF)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--flags", default="", help="bake flags for every method (default: the CLI's defaults)")
    parser.add_argument("--json", help="also write the timings here")
    args = parser.parse_args()
    RELIEFDF = args.reliefdf
    flags = shlex.split(args.flags)

    global _dask_client
    if distributed is not None:
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        _dask_client = distributed.Client(cluster)
        _dask_client.run(lambda: __import__("reliefdf"))  # loaded on both workers before any timing
    times: dict[str, list[float]] = {name: [] for name in METHODS}
    load_start = load_average()
    with tempfile.TemporaryDirectory() as tmp:
        inputs = make_inputs(Path(tmp))
        reference = None
        for run in range(args.repeat):
            for index, (name, method) in enumerate(METHODS.items()):
                out = Path(tmp) / f"out-{run}-{index}"
                out.mkdir()
                start = time.perf_counter()
                method(inputs, out, flags)
                times[name].append(time.perf_counter() - start)
                got = outputs(out)
                if len(got) != len(inputs):
                    sys.exit(f"{name} wrote {len(got)} files, expected {len(inputs)}")
                if reference is None:
                    reference = got
                elif got != reference:
                    sys.exit(f"{name} wrote other bytes than {next(iter(METHODS))}")
            print(f"... run {run + 1}/{args.repeat} (load average {load_average()})", file=sys.stderr, flush=True)

    base = statistics.median(times[BASELINE])
    flag_text = f" --flags \"{args.flags}\"" if args.flags else ""
    print(f"`bench/run_batch_bench.py --repeat {args.repeat}{flag_text}`: 16 maps of 256², each baked to .exr "
          f"({args.flags or 'default flags: donnelly, 16 slices'}); {cpu_model()}, {usable_cores()} usable cores, "
          f"load average {load_start} at the start and {load_average()} at the end; reliefdf {git_revision()}. "
          f"Median wall time of {args.repeat} runs per method, taken round-robin; all outputs byte-identical.\n")
    print("| method | wall time (s) | per map (ms) | speed-up against 16 processes one after another |")
    print("|---|---|---|---|")
    for name, samples in times.items():
        median = statistics.median(samples)
        print(f"| {name} | {median:.2f} | {1000 * median / 16:.0f} | {base / median:.2f}× |")
    if args.json:
        Path(args.json).write_text(json.dumps({"times": times, "flags": flags, "cpu": cpu_model(),
                                               "cores": usable_cores(), "reliefdf": git_revision()}, indent=2))


if __name__ == "__main__":
    main()
