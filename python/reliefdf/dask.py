"""Baking many height maps on a Dask cluster: reliefdf.bake_file mapped over a `distributed` client.

    from distributed import Client
    import reliefdf.dask

    client = Client("tcp://scheduler.example:8786")      # or Client() for a local cluster
    outcomes = reliefdf.dask.bake_many(inputs, outputs, client=client, slices=32, variant="both")
    failed = [o for o in outcomes if not o.ok]

Every worker needs the reliefdf package and must see the input and output paths (a shared file
system). Each file is one task; a file that fails is reported in its outcome and does not stop the
others. Outputs are written atomically by the worker that bakes them.
"""
from __future__ import annotations

import dataclasses
import functools
import os
from typing import Any, Optional, Sequence, Union

PathLike = Union[str, "os.PathLike[str]"]


@dataclasses.dataclass(frozen=True)
class BakeOutcome:
    """What became of one file: bake_file's result dict, or the one-line error that stopped it."""

    input: str
    output: str
    result: Optional[dict] = None
    error: Optional[str] = None  #: e.g. "Error: cannot open 'x.png': no such file"

    @property
    def ok(self) -> bool:
        return self.error is None


def _bake_one(input: str, output: str, options: dict) -> tuple:
    """The task a worker runs: (result, None), or (None, "<exception type>: <message>")."""
    import reliefdf

    try:
        return reliefdf.bake_file(input, output, **options), None
    except Exception as error:  # one file's failure is its outcome, whatever it is
        return None, f"{type(error).__name__}: {error}"


def _paths(paths: Sequence[PathLike], name: str) -> list[str]:
    if isinstance(paths, (str, bytes, os.PathLike)):
        raise TypeError(f"{name} must be a sequence of paths, not {type(paths).__name__}")
    return [os.fspath(p) for p in paths]


def bake_many(
    inputs: Sequence[PathLike], outputs: Sequence[PathLike], client: Any = None, **options: Any
) -> list[BakeOutcome]:
    """Bakes inputs[i] into outputs[i] for every i with reliefdf.bake_file(**options), one task per
    file on the workers of `client` (a distributed.Client; default: the current one, see
    distributed.default_client). Blocks until every task is done and returns one BakeOutcome per
    input, in order. A task that fails, even by losing its worker, fails only its own outcome.

    Raises TypeError if inputs or outputs is one path (a str is a sequence, of one-letter names) and
    ValueError if the lists differ in length or name an output twice.
    """
    from distributed import default_client

    inputs = _paths(inputs, "inputs")
    outputs = _paths(outputs, "outputs")
    if len(inputs) != len(outputs):
        raise ValueError(f"{len(inputs)} inputs but {len(outputs)} outputs")
    if len(set(map(os.path.abspath, outputs))) != len(outputs):
        raise ValueError("outputs must be distinct: two tasks would write the same file")
    client = client if client is not None else default_client()
    # pure=False: a rerun is a new bake (bake_file itself skips up-to-date outputs).
    futures = client.map(functools.partial(_bake_one, options=options), inputs, outputs, pure=False)
    outcomes = []
    for input, output, future in zip(inputs, outputs, futures):
        try:
            result, error = future.result()
        except Exception as lost:  # the task never returned (a worker died, the cluster went away)
            result, error = None, f"{type(lost).__name__}: {lost}"
        outcomes.append(BakeOutcome(input, output, result, error))
    return outcomes
