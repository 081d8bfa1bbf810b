"""The CLI's checks of its numbers in the Python package: an integer argument refuses a bool, and a
value out of its range at any size with one line naming the keyword and its range; a wrong type is
a TypeError saying what was expected."""
import re

import numpy as np
import pytest

import reliefdf
from conftest import load_png

GOOD = load_png("rocks")[:32, :32]

# --- integer arguments ----------------------------------------------------------------------------


def tracer():
    return reliefdf.Tracer(reliefdf.bake(GOOD, slices=2))


RAYS = (np.zeros((1, 2)), np.array([[0.0, 0.0, 1.0]]))
POINTS = (np.array([[1.0, 1.0, 0.0]]), np.array([[0.0, 0.0, -1.0]]))
IMAGE = np.zeros((8, 8, 3))

# (name, call with the keyword's value): every integer argument of the package.
INTEGER_ARGUMENTS = {
    "bake slices": ("slices", lambda v: reliefdf.bake(GOOD, slices=v)),
    "bake cones": ("cones", lambda v: reliefdf.bake(GOOD, variant="refined", cones=v)),
    "bake cone_sectors": ("cone_sectors", lambda v: reliefdf.bake(GOOD, cone_sectors=v)),
    "bake directions": ("directions", lambda v: reliefdf.bake(GOOD, directions=v)),
    "bake lateral_subdivision": ("lateral_subdivision", lambda v: reliefdf.bake(GOOD, lateral_subdivision=v)),
    "bake horizon": ("horizon", lambda v: reliefdf.bake(GOOD, horizon=v)),
    "bake threads": ("threads", lambda v: reliefdf.bake(GOOD, threads=v)),
    "bake max_voxels": ("max_voxels", lambda v: reliefdf.bake(GOOD, max_voxels=v)),
    "bake max_memory": ("max_memory", lambda v: reliefdf.bake(GOOD, max_memory=v)),
    "bake_file slices": ("slices", lambda v: reliefdf.bake_file("in.png", "out.vdb", slices=v)),
    "bake_file channel": ("channel", lambda v: reliefdf.bake_file("in.png", "out.vdb", channel=v)),
    "bake_file resize width": ("resize width", lambda v: reliefdf.bake_file("in.png", "out.vdb", resize=(v, 4))),
    "bake_file resize height": ("resize height", lambda v: reliefdf.bake_file("in.png", "out.vdb", resize=(4, v))),
    "bake_file threads": ("threads", lambda v: reliefdf.bake_file("in.png", "out.vdb", threads=v)),
    "bake_file max_voxels": ("max_voxels", lambda v: reliefdf.bake_file("in.png", "out.vdb", max_voxels=v)),
    "bake_file max_memory": ("max_memory", lambda v: reliefdf.bake_file("in.png", "out.vdb", max_memory=v)),
    "trace max_steps": ("max_steps", lambda v: tracer().trace(*RAYS, max_steps=v)),
    "trace fixed_steps": ("fixed_steps", lambda v: tracer().trace(*RAYS, fixed_steps=v)),
    "trace threads": ("threads", lambda v: tracer().trace(*RAYS, threads=v)),
    "visible threads": ("threads", lambda v: tracer().visible(*POINTS, threads=v)),
    "ssim radius": ("radius", lambda v: reliefdf.ssim(IMAGE, IMAGE, radius=v)),
}


@pytest.mark.parametrize("value", [2**63, 2**41, -(2**70)])
@pytest.mark.parametrize("argument", INTEGER_ARGUMENTS)
def test_an_integer_out_of_range_is_a_one_line_value_error_naming_its_range(argument, value):
    name, call = INTEGER_ARGUMENTS[argument]
    with pytest.raises(ValueError) as error:
        call(value)
    message = str(error.value)
    assert message.startswith(f"{name}: {value} is not a whole number in [") and message.endswith("]")
    assert "\n" not in message


def test_the_probe_s_huge_integers_are_value_errors():
    with pytest.raises(ValueError) as error:
        reliefdf.bake(GOOD, slices=2**63)
    assert str(error.value) == "slices: 9223372036854775808 is not a whole number in [1, 4096]"
    with pytest.raises(ValueError) as error:
        reliefdf.bake(GOOD, threads=2**40)
    assert str(error.value) == "threads: 1099511627776 is not a whole number in [0, 1024]"


@pytest.mark.parametrize("value", [True, False, np.True_])
@pytest.mark.parametrize("argument", INTEGER_ARGUMENTS)
def test_a_bool_is_not_an_integer(argument, value):
    name, call = INTEGER_ARGUMENTS[argument]
    with pytest.raises(TypeError) as error:
        call(value)
    assert str(error.value) == f"{name} must be an integer, not {type(value).__name__}"


@pytest.mark.parametrize("value", [16.0, "16", [16]])
def test_an_integer_argument_of_another_type_is_a_one_line_type_error(value):
    with pytest.raises(TypeError) as error:
        reliefdf.bake(GOOD, slices=value)
    assert str(error.value) == f"slices must be an integer, not {type(value).__name__}"


def test_integers_of_numpy_and_bounds_of_the_ranges_are_taken():
    assert reliefdf.bake(GOOD, slices=np.int64(3), threads=np.uint8(1)).shape == (3, 32, 32)
    assert reliefdf.bake(GOOD, slices=1, cones=0, max_voxels=2**32, max_memory=2**40).shape == (1, 32, 32)


# --- other numbers, and other types --------------------------------------------------------------


@pytest.mark.parametrize(
    "options, error, message",
    [
        ({"depth": True}, TypeError, "depth must be a number, not bool"),
        ({"max_angle": np.False_}, TypeError, "max_angle must be a number, not bool_"),
        ({"depth": "2"}, TypeError, "depth must be a number, not str"),
        ({"depth": 10**400}, ValueError, f"depth: {10**400} is not a finite number in [1e-06, 1000000.0]"),
        ({"interpolate_slices": -(10**400)}, ValueError, f"interpolate_slices: {-(10**400)} is not a finite number in [0.0, 1000000.0]"),
    ],
)
def test_a_real_argument_refuses_bools_other_types_and_huge_integers_in_one_line(options, error, message):
    with pytest.raises(error) as raised:
        reliefdf.bake(GOOD, **options)
    assert str(raised.value) == message


def test_real_arguments_take_integers_and_numpy_numbers():
    assert reliefdf.bake(GOOD, slices=2, depth=2, max_angle=np.float32(60)).depth == 2.0


@pytest.mark.parametrize("volume", [np.zeros((4, 4)), None, "rocks.vdb"])
def test_a_tracer_of_anything_but_a_volume_is_a_type_error_saying_what_it_takes(volume):
    with pytest.raises(TypeError) as error:
        reliefdf.Tracer(volume)
    assert str(error.value) == f"volume must be a reliefdf.Volume (from reliefdf.bake or reliefdf.read), not {type(volume).__name__}"


@pytest.mark.parametrize("resize", [4, (4,), (4, 4, 4), "4x4"])
def test_resize_must_be_a_pair(resize):
    with pytest.raises(TypeError) as error:
        reliefdf.bake_file("in.png", "out.vdb", resize=resize)
    assert str(error.value) == f"resize must be (width, height), two integers, not {type(resize).__name__}"


@pytest.mark.parametrize(
    "keyword, flag",
    [("slices", "--slices"), ("cones", "--cones"), ("cone_sectors", "--cone-sectors"), ("directions", "--directions"),
     ("lateral_subdivision", "--lateral-subdivision"), ("horizon", "--horizon"), ("threads", "--threads"),
     ("max_voxels", "--max-voxels"), ("max_memory", "--max-memory"), ("channel", "--channel")],
)
def test_an_integer_keyword_takes_the_range_of_its_cli_flag(cli, keyword, flag):
    with pytest.raises(ValueError) as error:
        reliefdf.bake_file("in.png", "out.vdb", **{keyword: -1})
    refused = cli("bake", "in.png", "-o", "out.vdb", f"{flag}=-1", check=False)
    assert refused.returncode == 2
    python_range = re.search(r"is not a whole number in (\[.*\])$", str(error.value)).group(1)
    assert f"'-1' is not a whole number in {python_range}" in refused.stderr
