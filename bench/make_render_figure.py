#!/usr/bin/env python3
"""Makes docs/figures/render_filters.png: `reliefdf render`'s texture filters at a grazing view.

Bakes data/bricks.png (`--variant both --slices 16 --horizon 16`) into a temporary directory and renders, at
elevation 15° (azimuth 30°, field of view 60°, the CLI's other defaults), one row per colour texture
(bricks, text): nearest | trilinear | ewa | ewa-visibility | reference (`--spp 256`) | the fetch heat
map of the view rays (`--steps-out` of the ewa render; the same for every filter). Each tile is a
256x256 PNG as the CLI writes it (8-bit sRGB); `oiiotool --mosaic` joins them, and `oiiotool --text`
labels them if it finds the DejaVu Sans font (otherwise the figure has no labels and the script says
so). Writes only docs/figures/render_filters.png (or --output).

usage: bench/make_render_figure.py [--binary PATH] [--output PATH] [--spp N] [--no-labels]
"""
from __future__ import annotations

import argparse
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CAMERA = "15,30,60"
SIZE = "256x256"
TEXTURES = ["bricks", "text"]
COLUMNS = ["nearest", "trilinear", "ewa", "ewa-visibility", "reference", "fetches"]


def run(cmd: list[str]) -> None:
    print("+ " + shlex.join(cmd), file=sys.stderr, flush=True)
    subprocess.run(cmd, check=True)


def label(oiiotool: str, tile: Path, text: str, out: Path) -> bool:
    """`tile` with `text` written in its top-left corner (white, over the dark background above the
    horizon); False if oiiotool cannot render text here (no font)."""
    proc = subprocess.run([oiiotool, str(tile), f"--text:x=6:y=20:size=16:color=1,1,1:font=DejaVuSans", text,
                           "-o", str(out)], capture_output=True, text=True)
    return proc.returncode == 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--binary", default=str(ROOT / "build" / "cli" / "reliefdf"), help="the reliefdf CLI")
    parser.add_argument("--output", default=str(ROOT / "docs" / "figures" / "render_filters.png"))
    parser.add_argument("--spp", type=int, default=256, help="rays per pixel of the reference (default 256)")
    parser.add_argument("--no-labels", action="store_true", help="no text on the tiles")
    args = parser.parse_args()
    oiiotool = shutil.which("oiiotool")
    if not oiiotool:
        sys.exit("oiiotool not found (Debian: apt-get install openimageio-tools)")
    if not Path(args.binary).is_file():
        sys.exit(f"{args.binary} not found: build the reliefdf target first (or pass --binary)")

    with tempfile.TemporaryDirectory(prefix="reliefdf-figure-") as tmp:
        tmp = Path(tmp)
        volume = tmp / "bricks.vdb"
        run([args.binary, "bake", str(ROOT / "data" / "bricks.png"), "-o", str(volume), "--variant", "both",
             "--slices", "16", "--horizon", "16", "-q"])
        tiles = []
        for texture in TEXTURES:
            common = ["--color", str(ROOT / "data" / f"{texture}_color.png"), "--size", SIZE, "--camera", CAMERA, "-q"]
            row = {}
            for column in COLUMNS[:4]:
                row[column] = tmp / f"{texture}_{column}.png"
                extra = ["--steps-out", str(tmp / f"{texture}_fetches.png")] if column == "ewa" else []
                run([args.binary, "render", str(volume), "-o", str(row[column]), "--filter", column] + common + extra)
            row["reference"] = tmp / f"{texture}_reference.png"
            run([args.binary, "render", str(volume), "-o", str(row["reference"]), "--spp", str(args.spp)] + common)
            row["fetches"] = tmp / f"{texture}_fetches.png"
            tiles += [row[c] for c in COLUMNS]

        names = {"reference": f"reference ({args.spp} spp)", "fetches": "fetches (ewa view rays)"}
        labelled = not args.no_labels
        if labelled:
            out = []
            for tile in tiles:
                column = next(c for c in COLUMNS if tile.stem.endswith("_" + c))
                texture = tile.stem[: -len(column) - 1]
                target = tile.with_name(tile.stem + "_labelled.png")
                if not label(oiiotool, tile, f"{names.get(column, column)}, {texture}", target):
                    print("oiiotool --text failed (no DejaVu Sans font?): the figure has no labels", file=sys.stderr)
                    labelled = False
                    break
                out.append(target)
            if labelled:
                tiles = out
        Path(args.output).parent.mkdir(parents=True, exist_ok=True)
        run([oiiotool, "--nosoftwareattrib"] + [str(t) for t in tiles] + ["--mosaic:pad=4", f"{len(COLUMNS)}x{len(TEXTURES)}",
                                                    "-d", "uint8", "-o", args.output])
    print(f"wrote {args.output}", file=sys.stderr)


if __name__ == "__main__":
    main()
