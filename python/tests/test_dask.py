"""reliefdf.dask.bake_many on a local cluster of two worker processes, against the serial CLI."""
import pytest
from distributed import Client, LocalCluster

import reliefdf.dask
from conftest import DATA

OPTIONS = {"slices": 8, "variant": "both", "cones": 4}
CLI_FLAGS = ["--slices", "8", "--variant", "both", "--cones", "4"]


@pytest.fixture(scope="module")
def client():
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            yield client


def test_bake_many_writes_the_bytes_of_the_serial_cli_and_a_failing_file_stops_no_other(client, cli, tmp_path):
    maps = sorted(DATA.glob("*.png"))
    assert len(maps) >= 7
    inputs = maps[:3] + [DATA / "missing.png"] + maps[3:]
    outputs = [tmp_path / "dask" / f"{p.stem}.exr" for p in inputs]
    outputs[0].parent.mkdir()
    outcomes = reliefdf.dask.bake_many(inputs, outputs, client=client, **OPTIONS)

    assert [o.input for o in outcomes] == [str(p) for p in inputs]
    failed = outcomes[3]
    assert not failed.ok and failed.error == f"Error: cannot open '{DATA / 'missing.png'}': no such file"
    assert not outputs[3].exists()
    (tmp_path / "cli").mkdir()
    for source, outcome, output in zip(inputs, outcomes, outputs):
        if source == inputs[3]:
            continue
        assert outcome.ok, outcome.error
        assert outcome.result["shape"] == (8, 256, 256) and not outcome.result["up_to_date"]
        expected = tmp_path / "cli" / output.name
        cli("bake", source, "-o", expected, *CLI_FLAGS, "-q")
        assert output.read_bytes() == expected.read_bytes(), output.name


def test_bake_many_reports_up_to_date_outputs_and_refuses_mismatched_lists(client, tmp_path):
    inputs = [DATA / "rocks.png", DATA / "studs.png"]
    outputs = [tmp_path / "rocks.exr", tmp_path / "studs.exr"]
    first = reliefdf.dask.bake_many(inputs, outputs, client=client, slices=4)
    again = reliefdf.dask.bake_many(inputs, outputs, client=client, slices=4)
    assert [o.result["up_to_date"] for o in first + again] == [False, False, True, True]
    with pytest.raises(ValueError, match="2 inputs but 1 outputs"):
        reliefdf.dask.bake_many(inputs, outputs[:1], client=client)
    with pytest.raises(ValueError, match="distinct"):
        reliefdf.dask.bake_many(inputs, [outputs[0], outputs[0]], client=client)


@pytest.mark.parametrize(
    "inputs, outputs, message",
    [
        ("rocks.png", ["rocks.exr"], "inputs must be a sequence of paths, not str"),
        ([DATA / "rocks.png"], "rocks.exr", "outputs must be a sequence of paths, not str"),
        (b"rocks.png", [b"rocks.exr"], "inputs must be a sequence of paths, not bytes"),
        (DATA / "rocks.png", ["rocks.exr"], "inputs must be a sequence of paths, not PosixPath"),
    ],
)
def test_bake_many_refuses_one_path_where_a_list_of_paths_belongs(client, inputs, outputs, message):
    # A string is a sequence too: of one-letter file names.
    with pytest.raises(TypeError) as error:
        reliefdf.dask.bake_many(inputs, outputs, client=client)
    assert str(error.value) == message
