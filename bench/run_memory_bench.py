#!/usr/bin/env python3
"""Peak memory of `reliefdf bake` against the estimate that --max-memory checks (bake_peak_bytes).

For each configuration it bakes a sample map with the CLI under GNU time and reports the measured
peak RSS above a baseline (the same bake of a 1 x 1 image, which loads the same libraries) next to
the estimate the CLI prints when --max-memory 1 refuses the same bake. The estimate is meant to be an
upper bound: the ratio measured / estimate should stay below 1.

usage: python3 bench/run_memory_bench.py [--cli build/cli/reliefdf] [--quick]
"""

import argparse
import os
import platform
import re
import subprocess
import tempfile

CONFIGS = [  # (size, slices, flags)
    (256, 32, ["--variant", "donnelly"]),
    (256, 32, ["--variant", "refined"]),
    (256, 32, ["--variant", "both"]),
    (256, 32, ["--variant", "both", "--cones", "8"]),
    (512, 32, ["--variant", "donnelly"]),
    (512, 32, ["--variant", "refined"]),
    (512, 32, ["--variant", "both", "--cones", "4"]),
    (1024, 32, ["--variant", "donnelly"]),
    (1024, 32, ["--variant", "refined"]),
]


def peak_kib(command):
    with tempfile.NamedTemporaryFile("r") as report:
        subprocess.run(["/usr/bin/time", "-f", "%M", "-o", report.name] + command, check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return int(report.read().split()[-1])


def estimate_mib(command):
    r = subprocess.run(command + ["--max-memory", "1"], capture_output=True, text=True)
    m = re.search(r"needs about (\d+) MiB", r.stderr)
    return int(m.group(1)) if m else 0  # 0: the estimate rounds below 1 MiB


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--cli", default="build/cli/reliefdf")
    parser.add_argument("--quick", action="store_true", help="256² configurations only")
    parser.add_argument("--map", default="data/rocks.png")
    args = parser.parse_args()
    configs = [c for c in CONFIGS if not args.quick or c[0] == 256]
    work = tempfile.mkdtemp(prefix="reliefdf-memory-")
    out = os.path.join(work, "out.vdb")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; map {args.map}; output .vdb")
    print("| volume | flags | measured peak above baseline (MiB) | estimate (MiB) | measured / estimate |")
    print("|---|---|---:|---:|---:|")
    for size, slices, flags in configs:
        base = [args.cli, "bake", args.map, "-o", out, "--slices", str(slices), "-q"] + flags
        baseline = peak_kib(base + ["--resize", "1x1"])
        measured = (peak_kib(base + ["--resize", f"{size}x{size}"]) - baseline) / 1024
        estimate = estimate_mib(base + ["--resize", f"{size}x{size}"])
        print(f"| {size}²×{slices} | `{' '.join(flags)}` | {measured:.0f} | {estimate} | {measured / estimate:.2f} |")
    os.remove(out)
    os.rmdir(work)


if __name__ == "__main__":
    main()
