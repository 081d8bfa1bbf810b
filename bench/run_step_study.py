#!/usr/bin/env python3
"""The step-count study: where does the refined map cut steps, and at what memory?

Bakes the sample maps and `favour` (a map made for the method: deep narrow pits between tall thin
walls) in every storage and binning, sweeps the relief depth, the cone angle and the lateral
resolution on a subset, runs `reliefdf compare` on each file in both modes (converge: sphere
tracing, then the exact walk; fixed: exactly 16 steps, no finish) on the same rays, and writes

- PREFIX.json: every row (setting, variant, grids, memory, converge and fixed-mode numbers);
- PREFIX.md: the Markdown tables of docs/step_study.md;
- PREFIX.svg: mean fetches against memory, one line per storage, the mean over the maps of the base
  setting, each relative to the Donnelly map of the same run.

Storage (the `storage` column):
  trilinear    the safe maps read by trilinear lookups: donnelly (stepped with -m), refined, cones
  nearest      the safe cell-min maps read by nearest lookups (`bake --lookup nearest`), when the
               reliefdf under test has that flag
  unsafe       the paper's storage: donnelly_unsafe and refined_unsafe (they can tunnel)

usage: bench/run_step_study.py [--rays N] [--reliefdf PATH] [--out PREFIX] [--maps a,b]
                               [--only base,depth,angle,resolution] [--storage trilinear,nearest,unsafe]
                               [--render-only]
Rows already in PREFIX.json that this run does not measure again are kept.
"""
import argparse
import json
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
SAMPLE_MAPS = ["bricks", "dunes", "rocks", "studs"]

# Binnings of the cone maps: (label, bake flags). "1x1" is the refined map alone.
BINNINGS = [
    ("1x1", []),
    ("2x4", ["--cones", "8", "--cone-sectors", "4"]),
    ("3x8", ["--cones", "24", "--cone-sectors", "8"]),
    ("grazing 4x1", ["--cones", "4", "--cone-sectors", "1", "--cone-band-spacing", "grazing"]),
    ("grazing 3x2", ["--cones", "6", "--cone-sectors", "2", "--cone-band-spacing", "grazing"]),
    ("grazing 4x2", ["--cones", "8", "--cone-sectors", "2", "--cone-band-spacing", "grazing"]),
]


def write_favour_map(path, size=256):
    """Deep narrow pits (2x2 texels, to the floor) on a plateau cut by tall one-texel walls: a 16-bit
    binary PGM (OpenImageIO reads PNM)."""
    rows = []
    for j in range(size):
        row = []
        for i in range(size):
            wall = i % 32 == 0 or j % 32 == 0
            pit = (i % 8 in (3, 4)) and (j % 8 in (3, 4)) and not wall
            h = 1.0 if wall else 0.0 if pit else 0.55
            row.append(int(round(h * 65535)))
        rows.append(row)
    with open(path, "wb") as f:
        f.write(f"P5\n{size} {size}\n65535\n".encode())
        for row in rows:
            for v in row:
                f.write(bytes([v >> 8, v & 255]))


def run(cmd):
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit(f"run_step_study: {' '.join(map(str, cmd))} failed: {result.stderr.strip()}")
    return result.stdout


def has_flag(reliefdf, flag):
    return flag in run([reliefdf, "bake", "--help"])


def settings(maps, only, nearest):
    """(group, map, label, resize, depth, angle, storage, bake flags) of every bake."""
    out = []

    def add(group, m, resize, depth, angle, storage, label, flags):
        out.append(dict(group=group, map=m, resize=resize, depth=depth, angle=angle, storage=storage, binning=label,
                        flags=flags))

    def storages(group, m, resize, depth, angle, binnings, unsafe=True):
        for label, flags in binnings:
            add(group, m, resize, depth, angle, "trilinear", label, ["--variant", "both"] + flags)
            if nearest and label in ("1x1", "grazing 4x2"):
                add(group, m, resize, depth, angle, "nearest", label, ["--variant", "both", "--lookup", "nearest"] + flags)
        if unsafe:
            add(group, m, resize, depth, angle, "unsafe", "1x1", ["--variant", "donnelly,donnelly_unsafe,refined_unsafe"])

    sweep_maps = [m for m in maps if m in ("rocks", "favour")]
    few = [b for b in BINNINGS if b[0] in ("1x1", "grazing 4x2")]
    if "base" in only:
        for m in maps:
            storages("base", m, 1, 16, 80, BINNINGS)
    if "depth" in only:
        for m in sweep_maps:
            for depth in (8, 32, 64):
                storages("depth", m, 1, depth, 80, few)
    if "angle" in only:
        for m in sweep_maps:
            for angle in (45, 60):
                storages("angle", m, 1, 16, angle, few)
    if "resolution" in only:
        for m in sweep_maps:
            for scale in (2, 4):
                # The same relief, sampled finer: the depth in volume texels grows with the scale.
                storages("resolution", m, scale, 16 * scale, 80, few, unsafe=False)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rays", type=int, default=20000)
    parser.add_argument("--reliefdf", default=str(ROOT / "build" / "cli" / "reliefdf"))
    parser.add_argument("--out", default=str(ROOT / "docs" / "figures" / "step_study"))
    parser.add_argument("--only", default="base,depth,angle,resolution")
    parser.add_argument("--maps", default=",".join(SAMPLE_MAPS + ["favour"]))
    parser.add_argument("--storage", default="trilinear,nearest,unsafe")
    parser.add_argument("--render-only", action="store_true")
    args = parser.parse_args()
    prefix = pathlib.Path(args.out)
    if args.render_only:
        render(json.loads(prefix.with_suffix(".json").read_text()), prefix)
        return
    only = set(args.only.split(","))
    maps = args.maps.split(",")
    storage = set(args.storage.split(","))
    nearest = has_flag(args.reliefdf, "--lookup")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        write_favour_map(tmp / "favour.pgm")
        todo = [s for s in settings(maps, only, nearest) if s["storage"] in storage]
        for n, s in enumerate(todo):
            source = tmp / "favour.pgm" if s["map"] == "favour" else ROOT / "data" / f"{s['map']}.png"
            out = tmp / f"v{n}.vdb"
            size = 256 * s["resize"]
            bake = [args.reliefdf, "bake", str(source), "-o", str(out), "-q", "--slices", "16", "--depth", str(s["depth"]),
                    "--max-angle", str(s["angle"]), "--resize", f"{size}x{size}"] + s["flags"]
            start = time.monotonic()
            run(bake)
            bake_s = time.monotonic() - start
            info = json.loads(run([args.reliefdf, "info", str(out), "--json"]))
            voxels = info["width"] * info["height"] * info["slices"]
            compare = [args.reliefdf, "compare", str(out), "--rays", str(args.rays), "--max-angle", str(s["angle"]),
                       "--json"]
            converge = json.loads(run(compare))["variants"]
            fixed = json.loads(run(compare + ["--mode", "fixed", "--steps", "16"]))["variants"]
            grids = {g["name"] for g in info["grids"]}
            for variant, c in converge.items():
                if variant in ("pom", "relaxed_cone") or variant not in fixed:
                    continue
                # The grids a variant steps: cones need the cone maps and the refined map (the shaders'
                # border fallback); every variant falls back to donnelly outside the cone.
                stepped = {"donnelly": 1, "refined": 2, "donnelly_unsafe": 1, "refined_unsafe": 2,
                           "cones": 2 + sum(1 for g in grids if g.startswith("cone"))}[variant]
                f = fixed[variant]
                rows.append(dict(s, flags=" ".join(s["flags"]), variant=variant, grids=stepped,
                                 memory_mib=stepped * voxels * 4 / 2**20, bake_s=round(bake_s, 2),
                                 mean_steps=c["mean_steps"], p99_steps=c["p99_steps"], mean_fetches=c["mean_fetches"],
                                 tunneled=c["tunneled"], max_error=c["max_error"], fixed16_mean_error=f["mean_error"],
                                 fixed16_p99_error=f["p99_error"], fixed16_past_hit=f["past_hit_share"],
                                 steps_by_height=c.get("steps_by_height"), by_angle=c.get("by_angle")))
            print(f"[{n}] {s['group']} {s['map']} {s['storage']} {s['binning']} depth {s['depth']} angle {s['angle']} "
                  f"x{s['resize']}: bake {bake_s:.1f} s", file=sys.stderr, flush=True)
    prefix.parent.mkdir(parents=True, exist_ok=True)
    old = json.loads(prefix.with_suffix(".json").read_text()) if prefix.with_suffix(".json").exists() else []
    fresh = {row_key(r) for r in rows}
    rows = [r for r in old if row_key(r) not in fresh] + rows
    prefix.with_suffix(".json").write_text(json.dumps(rows, indent=1))
    render(rows, prefix)
    print(f"wrote {prefix.with_suffix('.json')}, .md, .svg", file=sys.stderr)


def row_key(r):
    return tuple(r[k] for k in ("group", "map", "resize", "depth", "angle", "storage", "binning", "variant"))


def name(r):
    """The row's variant as the tables name it."""
    if r["variant"] == "donnelly":
        return "donnelly − m"
    if r["storage"] == "unsafe":
        return r["variant"]
    what = "refined" if r["variant"] == "refined" else "cones " + r["binning"]
    return what + (" nearest" if r["storage"] == "nearest" else "")


def distinct(rows):
    """One row per variant and setting: the donnelly row appears in every file of a setting (the
    same rays, the same numbers); the first one is kept."""
    seen, out = set(), []
    for r in rows:
        key = (r["group"], r["map"], r["resize"], r["depth"], r["angle"], name(r))
        if key not in seen:
            seen.add(key)
            out.append(r)
    return out


def reference(rows, r):
    """The donnelly row of the same setting (trilinear file)."""
    for q in rows:
        if q["variant"] == "donnelly" and all(q[k] == r[k] for k in ("group", "map", "resize", "depth", "angle")):
            return q
    return None


def render(rows, prefix):
    rows = distinct(rows)
    sys.path.insert(0, str(ROOT / "bench"))
    from machine_info import cpu_model, usable_cores  # noqa: E402
    md = [f"Machine: {cpu_model()}, {usable_cores()} usable cores.\n"]
    header = ("| map | variant | grids | MiB | mean steps | p99 | mean fetches | fetches / donnelly | steps / donnelly "
              "| tunnelled | error after 16 steps | past hit after 16 |")
    rule = "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"

    def line(r):
        d = reference(rows, r)
        fr = r["mean_fetches"] / d["mean_fetches"] if d else float("nan")
        sr = r["mean_steps"] / d["mean_steps"] if d else float("nan")
        return (f"| {r['map']} | {name(r)} | {r['grids']} | {r['memory_mib']:.1f} | {r['mean_steps']:.2f} | {r['p99_steps']} "
                f"| {r['mean_fetches']:.2f} | {fr:.3f} | {sr:.3f} | {r['tunneled']} | {r['fixed16_mean_error']:.3f} "
                f"| {100 * r['fixed16_past_hit']:.1f} % |")

    titles = {"base": "Base: 256² × 16, R = 16, 80°",
              "depth": "Relief depth R (256² × 16, 80°)",
              "angle": "Cone angle (256² × 16, R = 16)",
              "resolution": "Lateral resolution (`--resize`; R and the volume in texels of the bake, 16 slices, 80°)"}
    for group in ("base", "depth", "angle", "resolution"):
        g = [r for r in rows if r["group"] == group]
        if not g:
            continue
        md.append(f"### {titles[group]}\n")
        extra = {"depth": "R", "angle": "angle", "resolution": "scale"}.get(group)
        if extra:
            md.append(header.replace("| map |", f"| map | {extra} |"))
            md.append(rule.replace("|---|", "|---|---:|", 1))
        else:
            md.append(header)
            md.append(rule)
        for r in g:
            text = line(r)
            if extra:
                value = {"depth": r["depth"], "angle": r["angle"], "resolution": f"{r['resize']}×"}[group]
                text = text.replace(f"| {r['map']} |", f"| {r['map']} | {value} |", 1)
            md.append(text)
        md.append("")
    md += breakdown_tables(rows)
    prefix.with_suffix(".md").write_text("\n".join(md) + "\n")
    prefix.with_suffix(".svg").write_text(svg_plot(rows))


def breakdown_tables(rows):
    """Where the steps go (base setting): mean steps per ray by the height of their sample point above
    the surface, and mean steps by the ray's polar angle, for donnelly, the best safe cones and the
    paper's storage."""
    chosen = ["donnelly − m", "cones grazing 4x2", "cones grazing 4x2 nearest", "refined_unsafe"]
    base = [r for r in rows if r["group"] == "base" and name(r) in chosen and r.get("steps_by_height")]
    if not base:
        return []
    out = ["### Where the steps go (base setting)\n"]
    h = base[0]["steps_by_height"]
    labels = [f"{b['min']:g}–{b['max']:g}" if b["max"] is not None else f"≥ {b['min']:g}" for b in h]
    out.append("Mean sphere steps per ray taken at each height of the sample point above the surface (texels):\n")
    out.append("| map | variant | " + " | ".join(labels) + " | all |")
    out.append("|---|---|" + "---:|" * (len(labels) + 1))
    for r in base:
        cells = " | ".join(f"{b['mean_steps']:.2f}" for b in r["steps_by_height"])
        out.append(f"| {r['map']} | {name(r)} | {cells} | {r['mean_steps']:.2f} |")
    a = base[0]["by_angle"]
    angles = [f"{b['min_deg']:g}–{min(b['max_deg'], 80):g}°" for b in a]
    out.append("\nMean steps (and fetches) per ray by the ray's angle from the normal:\n")
    out.append("| map | variant | " + " | ".join(angles) + " |")
    out.append("|---|---|" + "---:|" * len(angles))
    for r in base:
        cells = " | ".join(f"{b['mean_steps']:.2f} ({b['mean_fetches']:.1f})" for b in r["by_angle"])
        out.append(f"| {r['map']} | {name(r)} | {cells} |")
    out.append("")
    return out


def svg_plot(rows):
    """Mean fetches / donnelly against memory (grids stepped), the mean over the base setting's maps,
    one line per storage family."""
    base = [r for r in rows if r["group"] == "base"]
    maps = sorted({r["map"] for r in base})
    families = {"trilinear, equal bands": ["refined", "cones 2x4", "cones 3x8"],
                "trilinear, grazing bands": ["refined", "cones grazing 4x1", "cones grazing 3x2", "cones grazing 4x2"],
                "nearest (cell-min)": ["refined nearest", "cones grazing 4x2 nearest"],
                "unsafe (paper storage)": ["donnelly_unsafe", "refined_unsafe"]}
    colours = ["#1f77b4", "#2ca02c", "#9467bd", "#d62728"]
    points = {}
    for fam, names in families.items():
        pts = []
        for n in names:
            sel = [r for r in base if name(r) == n]
            if len(sel) != len(maps) or not sel:
                continue
            ratio = sum(r["mean_fetches"] / reference(rows, r)["mean_fetches"] for r in sel) / len(sel)
            pts.append((sel[0]["grids"], ratio, n))
        if pts:
            points[fam] = sorted(pts)
    W, H, L, B, T, R = 720, 420, 70, 50, 30, 230
    xs = [p[0] for ps in points.values() for p in ps] or [1]
    ys = [p[1] for ps in points.values() for p in ps] + [1.0]
    x0, x1 = 0, max(xs) + 1
    y0, y1 = min(0.5, min(ys) - 0.05), max(ys) + 0.05
    X = lambda x: L + (x - x0) / (x1 - x0) * (W - L - R)
    Y = lambda y: H - B - (y - y0) / (y1 - y0) * (H - B - T)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="DejaVu Sans, sans-serif" font-size="12">',
           f'<rect width="{W}" height="{H}" fill="white"/>',
           f'<text x="{L}" y="18" font-size="14">Mean fetches relative to donnelly − m, mean over {len(maps)} maps (256² × 16)</text>']
    for k in range(int(x0), int(x1) + 1, 2):
        out.append(f'<line x1="{X(k)}" y1="{H - B}" x2="{X(k)}" y2="{T}" stroke="#eee"/>'
                   f'<text x="{X(k)}" y="{H - B + 16}" text-anchor="middle">{k}</text>')
    y = round(y0, 1)
    while y <= y1 + 1e-9:
        out.append(f'<line x1="{L}" y1="{Y(y)}" x2="{W - R}" y2="{Y(y)}" stroke="#eee"/>'
                   f'<text x="{L - 6}" y="{Y(y) + 4}" text-anchor="end">{y:.1f}</text>')
        y += 0.1
    out.append(f'<line x1="{L}" y1="{Y(1)}" x2="{W - R}" y2="{Y(1)}" stroke="#888" stroke-dasharray="4 3"/>')
    out.append(f'<text x="{(L + W - R) / 2}" y="{H - 12}" text-anchor="middle">grids stepped (memory in volumes of W × H × D floats)</text>')
    out.append(f'<text x="16" y="{(H - B + T) / 2}" transform="rotate(-90 16 {(H - B + T) / 2})" text-anchor="middle">fetches / donnelly − m</text>')
    for i, (fam, pts) in enumerate(points.items()):
        c = colours[i % len(colours)]
        path = " ".join(f"{X(p[0]):.1f},{Y(p[1]):.1f}" for p in pts)
        out.append(f'<polyline points="{path}" fill="none" stroke="{c}" stroke-width="2"/>')
        for p in pts:
            out.append(f'<circle cx="{X(p[0]):.1f}" cy="{Y(p[1]):.1f}" r="4" fill="{c}"><title>{p[2]}: {p[1]:.3f}</title></circle>')
        out.append(f'<rect x="{W - R + 15}" y="{T + 20 * i}" width="14" height="3" fill="{c}"/>'
                   f'<text x="{W - R + 35}" y="{T + 20 * i + 5}">{fam}</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    main()
