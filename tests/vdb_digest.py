#!/usr/bin/python3
"""Prints a SHA-256 of what a reliefdf .vdb holds: per grid in file order its name, metadata (names,
types, values; OpenVDB's own file_* statistics left out), background and every voxel of the volume's
index box, as float32 bytes. Two files with the same digest hold the same grids, values and metadata
whatever OpenVDB's file layout: run it on the old and the new bake when a .vdb row of
pinned_bakes.txt changes, to tell a change of the layout (the header, the file UUID, compression)
from a change of what the file holds.

usage: /usr/bin/python3 vdb_digest.py FILE     (Debian's python3-openvdb serves the system interpreter)
"""

import hashlib
import json
import sys

import numpy
import pyopenvdb as vdb


def main():
    grids, file_meta = vdb.readAll(sys.argv[1])
    digest = hashlib.sha256()
    digest.update(json.dumps(sorted((k, type(v).__name__, v) for k, v in file_meta.items())).encode())
    for grid in grids:
        meta = {k: v for k, v in grid.metadata.items() if not k.startswith("file_")}
        digest.update(json.dumps([grid.name, sorted((k, type(v).__name__, v) for k, v in meta.items()),
                                  grid.background]).encode())
        slices = 1 if grid.name == "surface" else meta["slices"]
        values = numpy.zeros((meta["width"], meta["height"], slices), dtype=numpy.float32)
        grid.copyToArray(values, ijk=(0, 0, 0))
        digest.update(values.tobytes())
    print(digest.hexdigest())


if __name__ == "__main__":
    main()
