"""Bad input raises the documented exceptions (ValueError for arguments, reliefdf.Error for files)
with one-line messages, and leaves no file behind."""
import os
import subprocess

import numpy as np
import pytest

import reliefdf
from conftest import DATA, load_png

GOOD = load_png("rocks")[:32, :32]


@pytest.mark.parametrize(
    "heights, message",
    [
        (GOOD.astype(np.int32), "heights must be float32, float64"),
        (GOOD.astype(np.complex64), "heights must be float32, float64"),
        (GOOD > 0, "heights must be float32, float64"),
        (np.zeros(16, np.float32), "2D"),
        (np.zeros((2, 4, 4), np.float32), "2D"),
        (np.zeros((0, 4), np.float32), "must lie in [1, 65536]"),
        (np.full((4, 4), np.nan, np.float32), "non-finite sample at pixel (0, 0)"),
        (np.array([[0.5, np.inf]]), "non-finite sample at pixel (1, 0)"),
        (np.array([[0.5, 0.5], [1.5, 0]], np.float32), "outside [0, 1]"),
        (np.array([[0.5, -0.25]]), "outside [0, 1]"),
        ("not an array", "2D"),
    ],
)
def test_bad_heights_raise_value_error(heights, message):
    with pytest.raises(ValueError) as error:
        reliefdf.bake(heights)
    assert message in str(error.value) and "\n" not in str(error.value)


@pytest.mark.parametrize(
    "options, message",
    [
        ({"slices": 0}, "slices: 0 is not a whole number in [1, 4096]"),
        ({"depth": -1.0}, "depth"),
        ({"depth": float("nan")}, "depth"),
        ({"variant": "best"}, "variant: 'best'"),
        ({"wrap": "mirror"}, "wrap: 'mirror'"),
        ({"max_angle": 95.0}, "max_angle"),
        ({"cones": 4}, "cones needs variant"),
        ({"variant": "both", "cones": 6, "cone_sectors": 4}, "not a multiple of cone_sectors"),
        ({"horizon_min_elevation": 5.0}, "needs horizon"),
        ({"horizon": 3}, "horizon"),
        ({"threads": -1}, "threads"),
        ({"cone_band_spacing": "log"}, "cone_band_spacing: 'log' is not equal or grazing"),
        ({"lookup": "cubic"}, "lookup: 'cubic' is not trilinear or nearest"),
    ],
)
def test_bad_bake_options_raise_value_error(options, message):
    with pytest.raises(ValueError, match=None) as error:
        reliefdf.bake(GOOD, **options)
    assert message in str(error.value)


def test_a_wrongly_typed_option_is_a_type_error():
    with pytest.raises(TypeError):
        reliefdf.bake(GOOD, slices="many")


def test_reading_missing_damaged_or_foreign_files_raises_reliefdf_error(tmp_path):
    assert issubclass(reliefdf.Error, OSError)
    with pytest.raises(reliefdf.Error, match="no such file"):
        reliefdf.read(tmp_path / "missing.vdb")
    garbage = tmp_path / "garbage.exr"
    garbage.write_bytes(b"\x76\x2f\x31\x01" + os.urandom(500))
    with pytest.raises(reliefdf.Error):
        reliefdf.read(garbage)
    good = tmp_path / "good.vdb"
    reliefdf.bake(GOOD, slices=2).write(good)
    truncated = tmp_path / "truncated.vdb"
    truncated.write_bytes(good.read_bytes()[:-200])
    with pytest.raises(reliefdf.Error) as error:
        reliefdf.read(truncated)
    assert "\n" not in str(error.value)
    with pytest.raises(reliefdf.Error):
        reliefdf.read(DATA / "rocks.png")  # an image, not a volume


def test_failed_writes_raise_and_leave_no_file(tmp_path):
    volume = reliefdf.bake(GOOD, slices=2)
    with pytest.raises(ValueError, match="unknown output extension '.png'"):
        volume.write(tmp_path / "v.png")
    with pytest.raises(reliefdf.Error):
        volume.write(tmp_path / "no" / "such" / "dir" / "v.vdb")
    (tmp_path / "taken.exr").mkdir()
    with pytest.raises(reliefdf.Error):
        volume.write(tmp_path / "taken.exr")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken.exr"]
    assert list((tmp_path / "taken.exr").iterdir()) == []


@pytest.mark.parametrize(
    "entries, directions, message",
    [
        (np.zeros((4, 3)), np.zeros((4, 3)), "entries must have shape (N, 2)"),
        (np.zeros((4, 2)), np.zeros((4, 2)), "directions must have shape (N, 3)"),
        (np.zeros(4), np.zeros((4, 3)), "entries must have shape (N, 2)"),
        (np.zeros((4, 2)), np.zeros((5, 3)), "entries has 4 rows, directions 5"),
        ([["a", "b"]], np.zeros((1, 3)), "entries must be an array of numbers"),
    ],
)
def test_bad_ray_arrays_raise_value_error(entries, directions, message):
    tracer = reliefdf.Tracer(reliefdf.bake(GOOD, slices=2))
    with pytest.raises(ValueError) as error:
        tracer.trace(entries, directions)
    assert message in str(error.value)


def test_bad_trace_options_and_visibility_queries_raise_value_error():
    tracer = reliefdf.Tracer(reliefdf.bake(GOOD, slices=2))
    rays = np.zeros((1, 2)), np.array([[0.0, 0.0, 1.0]])
    for options in ({"variant": "x"}, {"mode": "x"}, {"epsilon": 0.0}, {"walk": "x"}, {"max_steps": 0}):
        with pytest.raises(ValueError):
            tracer.trace(*rays, **options)
    with pytest.raises(ValueError, match="points must be finite"):
        tracer.visible(np.array([[np.nan, 0, 0]]), np.array([[0, 0, -1.0]]))
    with pytest.raises(ValueError, match="direction components"):
        tracer.visible(np.array([[1.0, 1, 0]]), np.array([[0, 0, -2.0]]))


def test_rays_that_do_not_go_down_or_are_not_finite_miss():
    tracer = reliefdf.Tracer(reliefdf.bake(GOOD, slices=2))
    result = tracer.trace(np.array([[1.0, 1.0], [np.nan, 1.0], [1.0, 1.0]]), np.array([[0, 0, -1.0], [0, 0, 1.0], [0, 0, 1.0]]))
    assert result["hit"].tolist() == [False, False, True]


def test_bake_file_failures_raise_the_documented_exceptions_and_write_nothing(tmp_path):
    out = tmp_path / "out.exr"
    with pytest.raises(reliefdf.Error, match="no such file"):
        reliefdf.bake_file(tmp_path / "missing.png", out)
    damaged = tmp_path / "damaged.png"
    damaged.write_bytes((DATA / "rocks.png").read_bytes()[:3000])
    with pytest.raises(reliefdf.Error) as error:
        reliefdf.bake_file(damaged, out)
    assert "\n" not in str(error.value)
    with pytest.raises(reliefdf.Error, match="max-voxels"):
        reliefdf.bake_file(DATA / "rocks.png", out, max_voxels=1000)
    with pytest.raises(ValueError, match="unknown output extension"):
        reliefdf.bake_file(DATA / "rocks.png", tmp_path / "out.tif")
    for options in ({"slices": 5000}, {"channel": -1}, {"resize": (0, 4)}, {"variant": "refined", "cones": 3}, {"max_memory": 0}):
        with pytest.raises(ValueError):
            reliefdf.bake_file(DATA / "rocks.png", out, **options)
    with pytest.raises(reliefdf.Error):
        reliefdf.bake_file(DATA / "rocks.png", tmp_path / "no" / "dir" / "out.vdb")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["damaged.png"]


def test_an_image_of_no_checked_format_needs_unverified(tmp_path):
    # DPX bytes named .png: OpenImageIO's DPX reader would take them; bake_file refuses them unless
    # unverified=True, which lets OpenImageIO pick its reader.
    dpx = tmp_path / "checker.dpx"
    subprocess.run(["oiiotool", str(DATA / "rocks.png"), "--resize", "16x16", "-o", str(dpx)], check=True)
    disguised = tmp_path / "disguised.png"
    dpx.rename(disguised)
    with pytest.raises(reliefdf.Error) as error:
        reliefdf.bake_file(disguised, tmp_path / "out.exr", slices=4)
    assert "its content is none of PNG, JPEG" in str(error.value) and "\n" not in str(error.value)
    assert not (tmp_path / "out.exr").exists()
    result = reliefdf.bake_file(disguised, tmp_path / "out.exr", slices=4, unverified=True)
    assert result["shape"] == (4, 16, 16)
