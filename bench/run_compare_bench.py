#!/usr/bin/env python3
"""Runs `reliefdf compare` on the sample maps and prints one table of the results.

Bakes each data/*.png with `--variant both --cones K` into a temporary directory, runs
`reliefdf compare --rays N --json` on it, and prints one Markdown row per map and variant: mean /
p99 steps and fetches, tunnelled rays, mean / max error, and the fetch and step ratios of
refined and cones against Donnelly and of every variant against POM, all from the same run. With
`--mode fixed` it runs `compare --mode fixed --steps S` instead (exactly S steps, no exact finish) and
prints mean / p50 / p99 error, the share of rays already past the true hit, and mean fetches.

usage: bench/run_compare_bench.py [--rays N] [--cones K] [--mode converge|fixed] [--steps S]
                                  [--reliefdf PATH] [--maps a,b] [--json PATH]
"""
import argparse
import json
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rays", type=int, default=1_000_000)
    parser.add_argument("--cones", type=int, default=8)
    parser.add_argument("--mode", choices=["converge", "fixed"], default="converge")
    parser.add_argument("--steps", type=int, default=16)
    parser.add_argument("--reliefdf", default=str(ROOT / "build" / "cli" / "reliefdf"))
    parser.add_argument("--maps", default="bricks,rocks,studs,dunes")
    parser.add_argument("--json", help="also write all results here")
    args = parser.parse_args()

    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.maps.split(","):
            volume = pathlib.Path(tmp) / f"{name}.vdb"
            subprocess.run([args.reliefdf, "bake", str(ROOT / "data" / f"{name}.png"), "-o", str(volume), "-q",
                            "--variant", "both", "--cones", str(args.cones)], check=True)
            mode = ["--mode", "fixed", "--steps", str(args.steps)] if args.mode == "fixed" else []
            out = subprocess.run([args.reliefdf, "compare", str(volume), "--rays", str(args.rays), "--json"] + mode,
                                 check=True, capture_output=True, text=True).stdout
            results[name] = json.loads(out)
            print(f"{name}: done", file=sys.stderr)

    if args.mode == "fixed":
        print(f"`bench/run_compare_bench.py --rays {args.rays} --cones {args.cones} --mode fixed --steps {args.steps}` "
              f"(256²×16 sample maps, 80° cone; exactly {args.steps} steps, no exact finish; POM: {args.steps} linear "
              f"samples and its bisections, relaxed cones: {args.steps} cone steps and its binary search):\n")
        print("| map | variant | mean fetches | mean error | p50 error | p99 error | past the hit |")
        print("|---|---|---|---|---|---|---|")
        for name, r in results.items():
            for variant, s in r["variants"].items():
                print(f"| {name} | {variant} | {s['mean_fetches']:.2f} | {s['mean_error']:.2e} | {s['p50_error']:.2e} | "
                      f"{s['p99_error']:.2e} | {100 * s['past_hit_share']:.2f} % |")
        if args.json:
            pathlib.Path(args.json).write_text(json.dumps(results, indent=2))
        return
    print(f"`bench/run_compare_bench.py --rays {args.rays} --cones {args.cones}` (256²×16 sample maps, 80° cone, ε 0.05):\n")
    print("| map | variant | mean steps | p99 steps | mean fetches | fetches / POM | steps / Donnelly | tunnelled | mean error | max error |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, r in results.items():
        v = r["variants"]
        for variant, s in v.items():
            print(f"| {name} | {variant} | {s['mean_steps']:.2f} | {s['p99_steps']} | {s['mean_fetches']:.2f} | "
                  f"{s['mean_fetches'] / v['pom']['mean_fetches']:.2f} | {s['mean_steps'] / v['donnelly']['mean_steps']:.2f} | "
                  f"{s['tunneled']} | {s['mean_error']:.2e} | {s['max_error']:.2e} |")
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
