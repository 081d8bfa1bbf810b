#!/usr/bin/env python3
"""Times `reliefdf render --filter ewa-visibility` with its two visibility tests on maps that store a
horizon map (`bake --horizon 16`): `--visibility trace` (ReliefTracer::visible for every texel of
every ellipse) against `--visibility horizon` (one lookup in the file's map), with plain `--filter ewa`
in the same run as the floor both sit on.

For every sample map (baked `--variant both --slices 16 --horizon 16` into a temporary directory),
frame size and camera elevation it renders the bricks colour texture once per column with
`--threads 1` and reports the seconds the CLI prints (loading, rendering, writing the EXR), then
trace / horizon. It prints Markdown: the command line, the machine, the table.

usage: bench/run_horizon_render_time.py [--sizes 256x256,512x512] [--elevations 15,30] [--maps a,b]
                                        [--binary PATH]
"""
from __future__ import annotations

import argparse
import re
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine_info import ROOT, cpu_model, git_revision, load_average, usable_cores  # noqa: E402

COLUMNS = [("ewa", ["--filter", "ewa"]),
           ("trace", ["--filter", "ewa-visibility", "--visibility", "trace"]),
           ("horizon", ["--filter", "ewa-visibility", "--visibility", "horizon"])]


def cli_seconds(command: list[str]) -> float:
    err = subprocess.run(command, check=True, capture_output=True, text=True).stderr
    match = re.search(r"\(([0-9.eE+-]+) s\)\s*$", err)
    if not match:
        raise SystemExit(f"no time in the output of {shlex.join(command)}: {err!r}")
    return float(match.group(1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", default="256x256,512x512")
    parser.add_argument("--elevations", default="15,30")
    parser.add_argument("--maps", default="bricks,rocks,studs,dunes")
    parser.add_argument("--binary", default=str(ROOT / "build" / "cli" / "reliefdf"))
    args = parser.parse_args()
    cli = args.binary
    print("Command: `" + shlex.join(["bench/run_horizon_render_time.py"] + sys.argv[1:]) + "`")
    print()
    print(f"Machine: {cpu_model()}, {usable_cores()} usable cores; reliefdf {git_revision()}; "
          f"load average {load_average()} at the start; every render `--threads 1`.")
    print()
    print("| map | size | elevation | ewa s | ewa-visibility, trace s | ewa-visibility, horizon s | trace / horizon |")
    print("|---|---|---:|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory(prefix="reliefdf-horizon-time-") as tmp:
        for name in args.maps.split(","):
            volume = Path(tmp) / f"{name}.vdb"
            subprocess.run([cli, "bake", str(ROOT / "data" / f"{name}.png"), "-o", str(volume), "--variant", "both",
                            "--slices", "16", "--horizon", "16", "-q"], check=True)
            for size in args.sizes.split(","):
                for elevation in args.elevations.split(","):
                    seconds = {}
                    for column, flags in COLUMNS:
                        seconds[column] = cli_seconds(
                            [cli, "render", str(volume), "-o", str(Path(tmp) / "out.exr"), "--size", size,
                             "--camera", f"{elevation},30,60", "--color", str(ROOT / "data" / "bricks_color.png"),
                             "--threads", "1"] + flags)
                    print(f"| {name} | {size} | {elevation}° | {seconds['ewa']:.3f} | {seconds['trace']:.3f} | "
                          f"{seconds['horizon']:.3f} | {seconds['trace'] / seconds['horizon']:.1f}× |", flush=True)


if __name__ == "__main__":
    main()
