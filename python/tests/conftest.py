"""Fixtures of the Python package's tests: the release build's CLI and trace_batch_reference (the
independent references), and the sample height maps. scripts/test_python.sh sets RELIEFDF_BUILD_DIR."""
import os
import pathlib
import subprocess

import numpy as np
import pytest
from PIL import Image

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "data"
# The 16-bit greyscale sample maps (the colour ones are RGB: the CLI reads their luminance).
GREY_MAPS = ["rocks", "bricks", "dunes", "studs"]


def build_dir() -> pathlib.Path:
    path = os.environ.get("RELIEFDF_BUILD_DIR")
    if not path:
        pytest.fail("set RELIEFDF_BUILD_DIR to a release build of reliefdf (scripts/test_python.sh does)")
    return pathlib.Path(path)


@pytest.fixture(scope="session")
def cli():
    """Runs the `reliefdf` binary of the build; returns the completed process (check=True)."""
    binary = build_dir() / "cli" / "reliefdf"

    def run(*args, check=True):
        return subprocess.run([str(binary), *map(str, args)], check=check, capture_output=True, text=True)

    return run


@pytest.fixture(scope="session")
def trace_reference():
    return build_dir() / "tests" / "trace_batch_reference"


def load_png(name: str) -> np.ndarray:
    """A sample map's samples as stored (uint16), read by Pillow: independent of OpenImageIO."""
    with Image.open(DATA / f"{name}.png") as image:
        return np.array(image)
