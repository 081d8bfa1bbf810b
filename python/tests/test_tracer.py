"""Tracer.trace against the C++ trace_batch (bit for bit), visible() against its second walk and
the traced hits, the GIL released while tracing, the travel bound of grazing rays, and Ctrl-C."""
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import reliefdf
from conftest import DATA, load_png


def random_rays(n, size, max_angle_deg, seed):
    """Entries uniform on the tile, directions uniform over the cone (cos theta uniform), plus a few
    rays the tracer must refuse (upward, NaN)."""
    rng = np.random.default_rng(seed)
    entries = rng.uniform(0, size, (n, 2))
    cos_theta = rng.uniform(np.cos(np.radians(max_angle_deg)), 1.0, n)
    phi = rng.uniform(0, 2 * np.pi, n)
    sin_theta = np.sqrt(1 - cos_theta**2)
    directions = np.stack([sin_theta * np.cos(phi), sin_theta * np.sin(phi), cos_theta], axis=1)
    directions[::997, 2] *= -1
    entries[::1009, 0] = np.nan
    return entries, directions


@pytest.fixture(scope="module")
def baked(tmp_path_factory, cli):
    """The CLI's bake of a sample map with every grid the tracer steps."""
    path = tmp_path_factory.mktemp("tracer") / "rocks.vdb"
    cli("bake", DATA / "rocks.png", "-o", path, "--variant", "both", "--cones", "8", "--slices", "16", "-q")
    return path


@pytest.mark.parametrize("variant, mode", [("donnelly", "converge"), ("refined", "converge"), ("cones", "converge"), ("refined", "fixed")])
def test_trace_equals_the_serial_cpp_trace_batch_bit_for_bit(variant, mode, baked, trace_reference, tmp_path):
    entries, directions = random_rays(30000, 256, 80, seed=len(variant) + len(mode))
    rays = tmp_path / "rays.bin"
    np.concatenate([entries, directions], axis=1).astype(np.float64).tofile(rays)
    hits = tmp_path / "hits.bin"
    subprocess.run([str(trace_reference), str(baked), str(rays), str(hits), variant, mode, "0.05"], check=True)
    expected = np.fromfile(hits, dtype=np.float64).reshape(-1, 8)

    result = reliefdf.Tracer(reliefdf.read(baked)).trace(entries, directions, variant=variant, mode=mode, epsilon=0.05)
    for column, key in enumerate(["hit", "t", "x", "y", "z", "steps", "fetches", "converged"]):
        got = result[key].astype(np.float64)
        assert got.shape == (30000,)
        # Bit for bit: the same doubles, NaN where the reference has NaN.
        assert np.array_equal(got.view(np.uint64), expected[:, column].view(np.uint64)), key
    assert 0 < result["hit"].sum() < 30000


def test_visible_agrees_between_its_two_walks_and_sees_back_out_of_every_hit(baked):
    volume = reliefdf.read(baked)
    tracer = reliefdf.Tracer(volume)
    entries, directions = random_rays(20000, 256, 70, seed=3)
    result = tracer.trace(entries, directions)
    hit = result["hit"] & result["converged"]
    points = np.stack([result["x"], result["y"], result["z"]], axis=1)[hit]
    back = -directions[hit]
    seen = tracer.visible(points, back)
    # A ray's first hit sees the viewer back along the ray (rounding may graze a few).
    assert seen.mean() > 0.99
    # Points below the surface, looking up, are hidden; the same queries by both walks agree.
    rng = np.random.default_rng(4)
    xy = rng.uniform(0, 256, (20000, 2))
    depth = np.full(20000, volume.depth * 0.999)
    up = np.column_stack([rng.uniform(-0.5, 0.5, (20000, 2)), -np.ones(20000)])
    up /= np.linalg.norm(up, axis=1, keepdims=True)
    queries = np.column_stack([xy, depth])
    pyramid = tracer.visible(queries, up)
    assert np.array_equal(pyramid, tracer.visible(queries, up, walk="cells"))
    assert 0 < pyramid.sum() < 20000 or not pyramid.any()


def test_a_tracer_keeps_its_volume_alive():
    tracer = reliefdf.Tracer(reliefdf.bake(load_png("studs"), variant="both", slices=8))
    entries, directions = random_rays(1000, 256, 60, seed=5)
    first = tracer.trace(entries, directions)["t"]
    import gc

    gc.collect()
    np.testing.assert_array_equal(tracer.trace(entries, directions)["t"], first)


# That the GIL is released is held by the next test without a clock: Python code runs while a trace
# does. What two Python threads gain in speed is a benchmark's question (bench/run_python_bench.py),
# not a test's: on a shared 2-core machine a timed assertion passes or skips by the load.


def test_python_code_runs_while_a_trace_runs(baked):
    tracer = reliefdf.Tracer(reliefdf.read(baked))
    entries, directions = random_rays(400000, 256, 80, seed=7)
    spins, done = [0], threading.Event()

    def spin():
        while not done.is_set():
            spins[0] += 1

    counter = threading.Thread(target=spin)
    counter.start()
    time.sleep(0.05)
    before = spins[0]
    tracer.trace(entries, directions, threads=1)
    during = spins[0] - before
    done.set()
    counter.join()
    # With the GIL held for the whole call the counter would stand still until it returned
    # (sys.getswitchinterval() lets it run at most once, for 5 ms).
    assert during > 10000, during


def grazing(n, dz, seed):
    """n unit directions at random azimuths whose z component is exactly dz (> 0 down, < 0 up)."""
    phi = np.random.default_rng(seed).uniform(0, 2 * np.pi, n)
    horizontal = np.sqrt(1 - dz * dz)
    return np.column_stack([horizontal * np.cos(phi), horizontal * np.sin(phi), np.full(n, dz)])


@pytest.fixture(scope="module")
def flat():
    """A tile whose surface is flat half way down (R = 4): a grazing ray meets it R / (2 d.z) along."""
    return reliefdf.Tracer(reliefdf.bake(np.full((64, 64), 0.5), slices=8, variant="both"))


def test_grazing_rays_give_up_at_the_travel_bound_and_no_view_rays_at_once(flat):
    R, n = 4.0, 200
    entries = np.random.default_rng(8).uniform(0, 64, (n, 2))
    for dz in [1e-8, 1e-12, 1e-300]:
        for max_travel in [1024.0, 64.0]:
            hits = flat.trace(entries, grazing(n, dz, 9), max_travel=max_travel)
            assert not hits["hit"].any() and hits["bound"].all(), dz
            assert not hits["converged"].any()
            # Where it gave up: max_travel R of horizontal travel (the stepping stops short of it here).
            travel = hits["t"] * np.sqrt(1 - dz * dz)
            np.testing.assert_allclose(travel, max_travel * R, rtol=1e-9)
            # The work: 64 steps at most, and the cells of that much travel.
            assert hits["fetches"].max() <= 64 + np.sqrt(2) * max_travel * R + 3, (dz, max_travel)
    # 1e-3 down: the surface is 500 R away, inside the default bound, outside one of 10 R.
    steep = grazing(n, 1e-3, 10)
    hits = flat.trace(entries, steep)
    assert hits["hit"].all() and hits["converged"].all() and not hits["bound"].any()
    np.testing.assert_allclose(hits["z"], R / 2, rtol=1e-9)
    assert flat.trace(entries, steep, max_travel=10)["bound"].all()
    # Level, upward and non-finite rays are no view rays: no hit, not at the bound, no work.
    for directions in [grazing(n, 0.0, 11), grazing(n, -1e-12, 12), np.full((n, 3), np.nan)]:
        hits = flat.trace(entries, directions)
        assert not hits["hit"].any() and not hits["bound"].any()
        assert (hits["fetches"] == 0).all()
    with pytest.raises(ValueError, match="max_travel"):
        flat.trace(entries, steep, max_travel=np.inf)


def test_visible_gives_up_at_the_travel_bound(flat):
    n = 200
    points = np.column_stack([np.random.default_rng(13).uniform(0, 64, (n, 2)), np.full(n, 2.0)])
    # Nothing hides a point from above on the flat tile: the way up 1e-3 high is 2000 texels (500 R)
    # long, within the default bound; 1e-12 high, beyond it, so not proven visible.
    assert flat.visible(points, grazing(n, -1e-3, 14)).all()
    assert not flat.visible(points, grazing(n, -1e-3, 14), max_travel=100).any()
    assert not flat.visible(points, grazing(n, -1e-12, 15)).any()
    assert not flat.visible(points, grazing(n, -1e-300, 16), walk="cells").any()


# Ctrl-C during a long trace: the child traces rays that each walk the whole default bound on a deep
# tile (64 relief depths of 1024 R: about 10^5 cells a ray, minutes for all of them; and without a
# bound, about 10^11 cells a ray), and the parent interrupts it once it is tracing. The child must
# raise KeyboardInterrupt out of trace() (between two rounds of rays) and exit; the 60 s it is given
# are far more than a round takes and far less than the trace.
CHILD = """
import sys
import numpy as np
import reliefdf

tracer = reliefdf.Tracer(reliefdf.bake(np.full((64, 64), 0.5), slices=4, depth=64, variant="donnelly"))
n = 1_000_000
rng = np.random.default_rng(1)
phi = rng.uniform(0, 2 * np.pi, n)
directions = np.column_stack([np.cos(phi), np.sin(phi), np.full(n, 1e-9)])
entries = rng.uniform(0, 64, (n, 2))
print("tracing", flush=True)
try:
    tracer.trace(entries, directions, threads=1)
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(3)
print("finished", flush=True)
"""


def test_ctrl_c_interrupts_a_long_trace():
    child = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "tracing", child.stderr.read()
        time.sleep(1)  # into trace(): the arrays are made, the call is the next statement
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        child.kill()
        child.communicate()
        pytest.fail("the trace went on for 60 s after SIGINT")
    assert child.returncode == 3, (child.returncode, out, err)
    assert "interrupted" in out
