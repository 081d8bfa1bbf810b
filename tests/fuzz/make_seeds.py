#!/usr/bin/python3
"""Writes the fuzz targets' seed corpora: bakes of the sample maps (data/*.png) by the given reliefdf
CLI, the sample maps in every image format the height-map target picks, and command lines.

usage: make_seeds.py RELIEFDF DATA_DIR OUT_DIR      (OUT_DIR/<target>/ per target in fuzz/CMakeLists.txt)

The seeds are committed in tests/fuzz/seeds/ (python3 tests/fuzz/make_seeds.py build/cli/reliefdf data
tests/fuzz/seeds), so that the fuzz gate (scripts/fuzz.sh) mutates the same bytes on every machine:
regenerate them when a file format changes, and commit the result.
"""

import pathlib
import shutil
import subprocess
import sys

# The order of kExtensions in fuzz_height_map.cpp: the first byte of an input selects its extension.
IMAGE_EXTENSIONS = [".png", ".tga", ".exr", ".tif", ".jpg", ".pgm", ".bmp", ".hdr", ".psd", ".dds"]

BAKES = [  # (sample map, flags): small, so the fuzzer mutates a few kilobytes
    ("bricks", ["--variant", "donnelly"]),
    ("dunes", ["--variant", "both", "--wrap", "clamp", "--horizon", "5"]),  # a horizon map in 2 EXR channels
    ("rocks", ["--variant", "refined", "--cones", "2", "--cone-sectors", "2"]),
    ("studs", ["--variant", "donnelly", "--half"]),
]
# The .ktx2 seeds' --bits per sample map (a .ktx2 takes --bits where the others take --half).
KTX2_BITS = {"bricks": "8", "dunes": "16", "rocks": "32", "studs": "8"}

COMMAND_LINES = [
    ["bake", "in.png", "-o", "out.vdb"],
    ["bake", "in.png", "-o", "out.exr", "--slices", "32", "--depth", "4.5", "--variant", "both", "--cones", "8"],
    ["bake", "in.png", "-o", "out.vdb", "--resize", "64x64", "--max-angle", "60", "--wrap", "clamp", "--half"],
    ["bake", "in.png", "-o", "out.vdb", "--channel", "1", "--invert", "--max-voxels", "1e6", "--threads", "2"],
    ["bake", "in.png", "-o", "out.vdb", "--horizon", "16", "--horizon-min-elevation", "3.5"],
    ["render", "out.vdb", "-o", "r.png", "--filter", "ewa-visibility", "--visibility", "auto", "--horizon-sectors", "8"],
    ["info", "--json", "out.vdb"],
    ["info", "--unverified", "old.vdb"],
    ["compare", "out.vdb", "--rays", "1000", "--seed", "7", "--epsilon", "0.01", "--pom-samples", "8,50"],
    ["compare", "out.exr", "--max-angle", "85", "--heatmap", "heat", "--plot", "plot.png", "--json"],
    ["--help"],
    ["bake", "--version"],
]


# The images carry no build path, command line or clock time (EXR and TIFF write DateTime), so the
# height-map seeds are the same bytes from every machine. (The committed .vdb seeds hold random file
# UUIDs: they were written before reliefdf derived the UUID from the file. Committing the seeds is what
# makes the gate's input fixed.)
OIIOTOOL = ["oiiotool", "--nosoftwareattrib"]
FIXED_DATE = ["--attrib", "DateTime", "2000:01:01 00:00:00"]


def run(command):
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def main():
    cli, data, out = sys.argv[1], pathlib.Path(sys.argv[2]), pathlib.Path(sys.argv[3])
    if out.exists():
        shutil.rmtree(out)
    for target in ("read_vdb", "read_exr", "read_ktx2", "height_map", "command_line"):
        (out / target).mkdir(parents=True)

    for name, flags in BAKES:
        for target, extension in (("read_vdb", ".vdb"), ("read_exr", ".exr")):
            path = out / target / f"{name}{extension}"
            run([cli, "bake", str(data / f"{name}.png"), "-o", str(path), "--resize", "16x16", "--slices", "4"] + flags)
        path = out / "read_ktx2" / f"{name}-{KTX2_BITS[name]}bit.ktx2"
        ktx2_flags = [flag for flag in flags if flag != "--half"] + ["--bits", KTX2_BITS[name]]
        run([cli, "bake", str(data / f"{name}.png"), "-o", str(path), "--resize", "16x16", "--slices", "4"] + ktx2_flags)
    # A .vdb as another tool (or reliefdf before the integrity trailer) writes it.
    bytes_ = (out / "read_vdb" / "bricks.vdb").read_bytes()
    (out / "read_vdb" / "bricks-no-trailer.vdb").write_bytes(bytes_[:-88])

    small = out / "small.png"
    for source in sorted(data.glob("*.png")):
        run(OIIOTOOL + [str(source), "--resize", "16x16"] + FIXED_DATE + ["-o", str(small)])
        for index, extension in enumerate(IMAGE_EXTENSIONS):
            converted = out / f"converted{extension}"
            try:
                run(OIIOTOOL + [str(small)] + FIXED_DATE + ["-o", str(converted)])
            except subprocess.CalledProcessError:
                continue  # a format this OpenImageIO cannot write
            seed = bytes([index]) + converted.read_bytes()
            (out / "height_map" / f"{source.stem}{extension}").write_bytes(seed)
            converted.unlink()
    small.unlink()

    for n, words in enumerate(COMMAND_LINES):
        (out / "command_line" / f"line{n}").write_bytes(b"\0".join(w.encode() for w in words))


if __name__ == "__main__":
    main()
