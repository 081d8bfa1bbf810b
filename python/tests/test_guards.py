"""The CLI's size guards in the Python package: bake() holds an array to max_voxels and max_memory from
its shape alone, before anything is copied or allocated; a real shortage of memory is a MemoryError
that says so."""
import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from PIL import Image

import reliefdf
from conftest import load_png

GOOD = load_png("rocks")[:32, :32]

# The address space a child interpreter gets: enough to import reliefdf and bake a small map, far
# less than the arrays below would take if they were copied or baked (1.5 GiB to 160 GiB).
ADDRESS_SPACE = 1 << 30


def raised_under_memory_limit(statement: str) -> dict:
    """Runs `statement` (after `import numpy as np, reliefdf`) in a fresh interpreter limited to
    ADDRESS_SPACE bytes of address space; returns {"type": ..., "message": ...} of what it raised
    ("type" None if nothing)."""
    program = textwrap.dedent(
        f"""
        import json, resource, sys
        resource.setrlimit(resource.RLIMIT_AS, ({ADDRESS_SPACE}, {ADDRESS_SPACE}))
        import numpy as np
        import reliefdf
        reliefdf.bake(np.zeros((16, 16), np.float32), slices=2, threads=1)  # the limit leaves room for a bake
        try:
            {statement}
            print(json.dumps({{"type": None, "message": ""}}))
        except BaseException as error:
            print(json.dumps({{"type": type(error).__name__, "message": str(error)}}))
        """
    )
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def lazy(height, width):
    """A (height, width) float32 array of one value that takes no memory (numpy.broadcast_to)."""
    return np.broadcast_to(np.float32(0.5), (height, width))


# --- max_voxels and max_memory -----------------------------------------------------------------


def test_bake_refuses_more_voxels_than_max_voxels_before_allocating():
    # 8192² x 64 slices: 2^32 voxels, four times the default max_voxels (2^30), 16 GiB of grid.
    raised = raised_under_memory_limit("reliefdf.bake(np.broadcast_to(np.float32(0.5), (8192, 8192)), slices=64)")
    assert raised["type"] == "ValueError", raised
    assert raised["message"] == "volume 8192x8192x64 has 4294967296 voxels, more than max_voxels 1073741824"


def test_max_voxels_counts_as_the_cli_does(cli, tmp_path):
    # 32 x 32 x 16 voxels in two grids (both): 32768. The CLI refuses the same image at one voxel fewer.
    assert reliefdf.bake(GOOD, slices=16, variant="both", max_voxels=32768).shape == (16, 32, 32)
    with pytest.raises(ValueError) as error:
        reliefdf.bake(GOOD, slices=16, variant="both", max_voxels=32767)
    assert str(error.value) == "volume 32x32x16 in 2 grids has 32768 voxels, more than max_voxels 32767"
    png = tmp_path / "good.png"
    Image.fromarray(GOOD).save(png)
    refused = cli("bake", png, "-o", tmp_path / "out.exr", "--slices", "16", "--variant", "both", "--max-voxels", "32767",
                  check=False)
    assert refused.returncode == 1
    assert "volume 32x32x16 in 2 grids has 32768 voxels, more than --max-voxels 32767" in refused.stderr
    with pytest.raises(ValueError, match="with a 8-sector horizon map has 24576 voxels"):
        reliefdf.bake(GOOD, slices=16, horizon=8, max_voxels=24575)


def test_bake_refuses_a_bake_whose_estimated_peak_exceeds_max_memory():
    heights = np.zeros((256, 256), np.float32)
    with pytest.raises(ValueError) as error:
        reliefdf.bake(heights, slices=16, max_memory=1)
    message = str(error.value)
    assert message.startswith("baking 256x256x16 (donnelly) needs about ") and message.endswith(" MiB, more than max_memory 1 MiB")
    assert reliefdf.bake(heights, slices=16, max_memory=1024).shape == (16, 256, 256)


@pytest.mark.parametrize(
    "options, message",
    [
        ({"max_voxels": 0}, "max_voxels: 0 is not a whole number in [1, 4294967296]"),
        ({"max_voxels": 2**32 + 1}, "max_voxels: 4294967297 is not a whole number in [1, 4294967296]"),
        ({"max_memory": 0}, "max_memory: 0 is not a whole number in [1, 1099511627776]"),
    ],
)
def test_the_guards_take_the_cli_ranges(options, message):
    with pytest.raises(ValueError) as error:
        reliefdf.bake(GOOD, **options)
    assert str(error.value) == message


# --- arrays checked by shape before any copy ----------------------------------------------------


def test_a_huge_lazy_array_is_refused_from_its_shape_without_a_copy():
    # 50000²: 10 GB as a contiguous float32 copy, 160 GB of grid at 16 slices.
    raised = raised_under_memory_limit("reliefdf.bake(np.broadcast_to(np.float32(0.5), (50000, 50000)))")
    assert raised["type"] == "ValueError", raised
    assert "more than max_voxels 1073741824" in raised["message"]
    # What no guard refuses is refused from the shape before the copy too.
    raised = raised_under_memory_limit("reliefdf.bake(np.broadcast_to(np.float32(0.5), (70000, 70000)))")
    assert raised == {"type": "ValueError", "message": "heights of 70000x70000 samples: width and height must lie in [1, 65536]"}
    raised = raised_under_memory_limit("reliefdf.bake(np.broadcast_to(np.int32(1), (50000, 50000)))")
    assert raised["type"] == "ValueError" and raised["message"].startswith("heights must be float32, float64"), raised


def test_an_array_like_that_declares_its_shape_is_checked_before_numpy_converts_it():
    class Lazy:  # as a Dask array: computing it is what the guards are there to prevent
        shape = (50000, 50000)
        dtype = np.dtype(np.float32)

        def __array__(self, *args, **kwargs):
            raise AssertionError("converted")

    with pytest.raises(ValueError) as error:
        reliefdf.bake(Lazy())
    assert str(error.value) == "heights is 50000x50000 = 2500000000 pixels, more than max_voxels 1073741824"


def test_running_out_of_memory_is_a_memory_error_that_says_so():
    # Within the guards (9e8 voxels, no memory limit), beyond the child's address space: the copy
    # fails, and says that it is memory.
    raised = raised_under_memory_limit(
        "reliefdf.bake(np.broadcast_to(np.float32(0.5), (30000, 30000)), slices=1, max_voxels=2**32, max_memory=2**40)")
    assert raised["type"] == "MemoryError", raised
    assert raised["message"].startswith("heights: ") and "allocate" in raised["message"] and "\n" not in raised["message"]
    # The array fits, its samples as floats do not.
    raised = raised_under_memory_limit(
        "reliefdf.bake(np.zeros((16000, 16000), np.uint8), slices=1, max_voxels=2**32, max_memory=2**40)")
    assert raised == {"type": "MemoryError", "message": "baking 16000x16000x1: out of memory"}
