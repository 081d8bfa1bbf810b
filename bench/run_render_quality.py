#!/usr/bin/env python3
"""Measures `reliefdf render`'s texture filters against its supersampled reference.

For every sample map x camera elevation x colour texture it bakes the map once (into a temporary
directory, `reliefdf bake data/<map>.png --variant both --slices 16 --horizon 16`), renders the reference
(`--spp N`) and each filter (nearest, bilinear, trilinear, ewa, ewa-visibility) as linear EXR with the
same camera, and compares each filter with the reference: PSNR (dB, linear RGB clamped to [0, 1],
every pixel of the frame) and SSIM (luminance, Gaussian window sigma 1.5). Each render's time is the
one the CLI prints (volume and texture loading, the render and writing the EXR) and the wall time of
its process.

It prints Markdown: the command line and the machine, one PSNR table per elevation (rows map x
texture), the mean PSNR and SSIM per filter and elevation, ewa-visibility minus ewa per view, and the
mean render time per filter.

usage: bench/run_render_quality.py [--size WxH] [--spp N] [--maps a,b] [--elevations 15,30]
                                   [--textures checker,text] [--filters ewa,ewa-visibility/trace]
                                   [--jobs J] [--threads T] [--binary PATH] [--keep DIR] [--json PATH]
"""
from __future__ import annotations

import argparse
import concurrent.futures
import json
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from render_metrics import (ROOT, cpu_model, git_revision, load_average, nonfinite_pixels, psnr, read_image,  # noqa: E402
                            ssim, stale_binary, usable_cores)

FILTERS = ["nearest", "bilinear", "trilinear", "ewa", "ewa-visibility", "ewa-visibility/nb"]
# A column is a --filter name with optional suffixes: "/nb", the footprint from differences of
# neighbouring pixels' hits (--footprint neighbours) instead of the top plane's Jacobian; "/trace",
# ewa-visibility testing every texel with ReliefTracer::visible (--visibility trace) instead of the
# horizon map. E.g. "ewa-visibility/nb/trace".
SUFFIX_FLAGS = {"nb": ["--footprint", "neighbours"], "trace": ["--visibility", "trace"]}
FILTER_NAMES = ["nearest", "bilinear", "trilinear", "ewa", "ewa-visibility"]
# The CLI options the views leave at their defaults; the header prints them as `render --help` does.
DEFAULTED = ["distance", "light", "variant", "footprint", "visibility", "horizon-sectors", "weight", "pixel-sigma",
             "max-anisotropy"]
_HELP_DEFAULT = re.compile(r"^\s+--([\w-]+) [A-Z]+(?::[^=\n]*)?=(\S+)", re.M)
ALL_MAPS = ["bricks", "rocks", "studs", "dunes"]
ALL_TEXTURES = ["checker", "bricks", "text"]
AZIMUTH, FOV = 30, 60
BACKGROUND = np.array([0.02, 0.02, 0.03])  # ReliefRenderer::kBackground: pixels whose rays all miss the relief
_SECONDS = re.compile(r"\(([0-9.eE+-]+) s\)\s*$")


def filter_flags(column: str) -> list[str]:
    """The render flags of a column name (see FILTERS); ValueError for an unknown name or suffix."""
    name, *suffixes = column.split("/")
    if name not in FILTER_NAMES or any(x not in SUFFIX_FLAGS for x in suffixes):
        raise ValueError(f"unknown filter column '{column}': a filter of {', '.join(FILTER_NAMES)} "
                         f"with optional suffixes /{', /'.join(SUFFIX_FLAGS)}")
    return ["--filter", name] + [flag for x in suffixes for flag in SUFFIX_FLAGS[x]]


def cli_defaults(binary: str) -> dict:
    """The defaults `reliefdf render --help` prints for the options in DEFAULTED."""
    text = subprocess.run([binary, "render", "--help"], capture_output=True, text=True).stdout
    found = dict(_HELP_DEFAULT.findall(text))
    return {name: found[name] for name in DEFAULTED if name in found}


def texture_path(name: str) -> Path:
    return ROOT / "data" / f"{name}_color.png"


def render(args, volume: Path, texture: str, elevation: float, out: Path, mode: list[str]) -> dict:
    """One `reliefdf render` to `out`; its CLI-reported and process wall seconds."""
    cmd = [args.binary, "render", str(volume), "-o", str(out), "--color", str(texture_path(texture)),
           "--size", args.size, "--camera", f"{elevation:g},{AZIMUTH},{FOV}", "--threads", str(args.threads)] + mode
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"{shlex.join(cmd)} failed ({proc.returncode}):\n{proc.stderr}")
    last = proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else ""
    match = _SECONDS.search(last)
    return {"cli_s": float(match.group(1)) if match else None, "wall_s": wall}


def run_view(args, volume: Path, map_name: str, elevation: float, texture: str, work: Path) -> dict:
    """The reference and every filter of one view, and each filter's PSNR and SSIM against it."""
    stem = f"{map_name}_e{elevation:g}_{texture}"
    ref_path = work / f"{stem}_reference.exr"
    result = {"map": map_name, "elevation": elevation, "texture": texture,
              "reference": render(args, volume, texture, elevation, ref_path, ["--spp", str(args.spp)]), "filters": {}}
    reference = read_image(ref_path)
    result["reference"]["nonfinite"] = nonfinite_pixels(reference)
    result["background_share"] = float(np.all(np.abs(reference - BACKGROUND) < 1e-6, axis=-1).mean())
    for f in args.filters:
        path = work / f"{stem}_{f.replace('/', '-')}.exr"
        timing = render(args, volume, texture, elevation, path, filter_flags(f))
        image = read_image(path)
        result["filters"][f] = {**timing, "psnr": psnr(image, reference), "ssim": ssim(image, reference),
                                "nonfinite": nonfinite_pixels(image)}
        if not args.keep:
            path.unlink()
    if not args.keep:
        ref_path.unlink()
    return result


def fmt(x: float, digits: int = 2) -> str:
    return "inf" if x == float("inf") else f"{x:.{digits}f}"


def ewa_visibility_minus_ewa(p, results: list[dict], elevations: list[float]) -> None:
    p("### ewa-visibility minus ewa, PSNR (dB) per view\n")
    delta = [(r, r["filters"]["ewa-visibility"]["psnr"] - r["filters"]["ewa"]["psnr"]) for r in results]
    p("| elevation | views | mean | min | max | views where it loses |")
    p("|---:|---:|---:|---:|---:|---:|")
    for e in elevations + [None]:
        d = [x for r, x in delta if e is None or r["elevation"] == e]
        label = "all" if e is None else f"{e:g}°"
        p(f"| {label} | {len(d)} | {np.mean(d):+.2f} | {min(d):+.2f} | {max(d):+.2f} | {sum(x < 0 for x in d)} |")
    losses = [(r, x) for r, x in delta if x < 0]
    p("")
    if losses:
        p("Views where ewa-visibility has the lower PSNR:\n")
        p("| map | elevation | texture | ewa | ewa-visibility | difference | SSIM ewa | SSIM ewa-visibility |")
        p("|---|---:|---|---:|---:|---:|---:|---:|")
        for r, x in sorted(losses, key=lambda t: t[1]):
            a, b = r["filters"]["ewa"], r["filters"]["ewa-visibility"]
            p(f"| {r['map']} | {r['elevation']:g}° | {r['texture']} | {fmt(a['psnr'])} | {fmt(b['psnr'])} | "
              f"{x:+.2f} | {a['ssim']:.4f} | {b['ssim']:.4f} |")
    else:
        p("ewa-visibility has the higher PSNR in every view.")
    p("")


def report(args, results: list[dict], info: dict) -> str:
    lines = []
    p = lines.append
    p("# reliefdf render: texture filters against the supersampled reference\n")
    p("```sh")
    p(info["command"])
    p("```\n")
    p(f"Machine: {info['cpu']}, {info['cores']} usable cores; reliefdf {info['reliefdf']}; "
      f"load average {info['load_start']} at the start, {info['load_end']} at the end; "
      f"{args.jobs} render(s) at a time, `--threads {args.threads}` each.")
    if info["stale"]:
        p(f"\n**WARNING**: sources are newer than {args.binary}: rebuild, or these numbers are not the tree's.")
    p("")
    defaults = ", ".join(f"`--{k} {v}`" for k, v in info["cli_defaults"].items())
    columns = ", ".join(f"{f} (`{shlex.join(filter_flags(f))}`)" for f in args.filters)
    p(f"Views: {args.size}, `--camera ELEV,{AZIMUTH},{FOV}`, no shadows, the CLI's defaults for the rest ({defaults}); "
      f"columns: {columns}; maps baked with `reliefdf bake data/<map>.png --variant both --slices 16 --horizon 16`; "
      f"colour textures `data/<texture>_color.png`. Reference: `--spp {args.spp}` "
      f"(seed 0). PSNR: linear RGB clamped to [0, 1], peak 1, over every pixel of the frame (the background "
      f"above the horizon included, identical in all renders). SSIM: Rec. 709 luminance of the clamped linear "
      f"RGB, 11×11 Gaussian window σ = 1.5, K1 = 0.01, K2 = 0.03, L = 1, mean over window positions inside the "
      f"frame. NaN pixels count as 0 in both. \"background\": the share of pixels that show only the background "
      f"in the reference (no sub-pixel ray meets the relief).\n")

    elevations = sorted({r["elevation"] for r in results})
    for e in elevations:
        p(f"### PSNR (dB), elevation {e:g}°\n")
        p("| map | texture | " + " | ".join(args.filters) + " |")
        p("|---|---|" + "---:|" * len(args.filters))
        for r in results:
            if r["elevation"] == e:
                p(f"| {r['map']} | {r['texture']} | " + " | ".join(fmt(r["filters"][f]["psnr"]) for f in args.filters) + " |")
        p("")

    for metric, digits, title in (("psnr", 2, "Mean PSNR (dB)"), ("ssim", 4, "Mean SSIM")):
        p(f"### {title} per filter and elevation\n")
        p("| elevation | views | background | " + " | ".join(args.filters) + " |")
        p("|---:|---:|---:|" + "---:|" * len(args.filters))
        for e in elevations + [None]:
            rows = [r for r in results if e is None or r["elevation"] == e]
            label = "all" if e is None else f"{e:g}°"
            share = 100 * float(np.mean([r["background_share"] for r in rows]))
            p(f"| {label} | {len(rows)} | {share:.1f} % | " + " | ".join(
                fmt(float(np.mean([r["filters"][f][metric] for r in rows])), digits) for f in args.filters) + " |")
        p("")

    if "ewa" in args.filters and "ewa-visibility" in args.filters:
        ewa_visibility_minus_ewa(p, results, elevations)

    p("### Mean render time per filter\n")
    p(f"Seconds per {args.size} render, mean over {len(results)} views: as the CLI reports it (loading the volume "
      f"and texture, rendering, writing the EXR) and the wall time of the process.\n")
    p("| render | CLI s | process s |")
    p("|---|---:|---:|")
    rows = [(f, [r["filters"][f] for r in results]) for f in args.filters]
    rows.append((f"reference (--spp {args.spp})", [r["reference"] for r in results]))
    for name, timings in rows:
        cli = [t["cli_s"] for t in timings if t["cli_s"] is not None]
        p(f"| {name} | {np.mean(cli):.3f} | {np.mean([t['wall_s'] for t in timings]):.3f} |" if cli else
          f"| {name} | n/a | {np.mean([t['wall_s'] for t in timings]):.3f} |")
    p("")

    bad = [(r, name, t["nonfinite"]) for r in results
           for name, t in [("reference", r["reference"])] + list(r["filters"].items()) if t["nonfinite"]]
    if bad:
        p("### Renders with NaN or infinite pixels\n")
        p("| map | elevation | texture | render | pixels |")
        p("|---|---:|---|---|---:|")
        for r, name, n in bad:
            p(f"| {r['map']} | {r['elevation']:g}° | {r['texture']} | {name} | {n} |")
        p("")
    p(f"Total run time: {info['run_s'] / 60:.1f} min.")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="256x256", help="render size WxH (default 256x256)")
    parser.add_argument("--spp", type=int, default=256, help="rays per pixel of the reference (default 256)")
    parser.add_argument("--maps", default=",".join(ALL_MAPS), help="sample maps in data/ (default all four)")
    parser.add_argument("--elevations", default="15,30,60", help="camera elevations in degrees (default 15,30,60)")
    parser.add_argument("--textures", default=",".join(ALL_TEXTURES),
                        help="colour textures data/<name>_color.png (default checker,bricks,text)")
    parser.add_argument("--filters", default=",".join(FILTERS),
                        help="columns: filters with optional /nb and /trace suffixes (default " + ",".join(FILTERS) + ")")
    parser.add_argument("--jobs", type=int, default=1, help="views rendered at a time (default 1)")
    parser.add_argument("--threads", type=int, default=1, help="--threads of each render (default 1; 0 = all cores)")
    parser.add_argument("--binary", default=str(ROOT / "build" / "cli" / "reliefdf"), help="the reliefdf CLI")
    parser.add_argument("--keep", help="keep every EXR in this directory instead of deleting them")
    parser.add_argument("--json", help="also write every measurement here")
    args = parser.parse_args()

    if not Path(args.binary).is_file():
        sys.exit(f"{args.binary} not found: build the reliefdf target first (or pass --binary)")
    if not shutil.which("oiiotool"):
        sys.exit("oiiotool not found (Debian: apt-get install openimageio-tools)")
    maps = args.maps.split(",")
    elevations = [float(e) for e in args.elevations.split(",")]
    textures = args.textures.split(",")
    args.filters = args.filters.split(",")
    try:
        for f in args.filters:
            filter_flags(f)
    except ValueError as e:
        sys.exit(str(e))
    for t in textures:
        if not texture_path(t).is_file():
            sys.exit(f"no colour texture {texture_path(t)}")

    info = {"command": shlex.join(["bench/run_render_quality.py"] + sys.argv[1:]), "cpu": cpu_model(),
            "cores": usable_cores(), "reliefdf": git_revision(), "load_start": load_average(),
            "stale": stale_binary(Path(args.binary)), "cli_defaults": cli_defaults(args.binary)}
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="reliefdf-quality-") as tmp:
        work = Path(args.keep) if args.keep else Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        volumes = {}
        for m in maps:
            volumes[m] = Path(tmp) / f"{m}.vdb"
            subprocess.run([args.binary, "bake", str(ROOT / "data" / f"{m}.png"), "-o", str(volumes[m]),
                            "--variant", "both", "--slices", "16", "--horizon", "16", "-q"], check=True)
        views = [(m, e, t) for e in elevations for m in maps for t in textures]
        results = [None] * len(views)
        with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            futures = {pool.submit(run_view, args, volumes[m], m, e, t, work): i for i, (m, e, t) in enumerate(views)}
            for done, future in enumerate(concurrent.futures.as_completed(futures), 1):
                i = futures[future]
                results[i] = future.result()
                m, e, t = views[i]
                print(f"[{done}/{len(views)}] {m} {e:g}° {t}: reference {results[i]['reference']['wall_s']:.1f} s, "
                      f"{time.perf_counter() - start:.0f} s so far", file=sys.stderr, flush=True)
    info["run_s"] = time.perf_counter() - start
    info["load_end"] = load_average()
    print(report(args, results, info))
    if args.json:
        Path(args.json).write_text(json.dumps({"info": info, "args": vars(args), "views": results}, indent=2))


if __name__ == "__main__":
    main()
