#!/usr/bin/env python3
"""Bit-flip sweep of a .vdb: flips one bit per run and checks what `reliefdf info --json` does.

Flipped: one random bit of every byte of the OpenVDB file header, of every grid's metadata block and
of the integrity trailer, plus --random flips at random payload offsets. For each flipped file the
run must either exit 1 with one line on stderr, or exit 0 with the original's `info --json` output
(same shape, metadata and per-grid statistics); it must print no sanitizer report; and its peak
memory (ru_maxrss) may exceed the baseline, `reliefdf info` on a file of the trailer alone (which
loads and initialises the same libraries), by at most --memory-factor times the volume's honest size (the
bytes of its grids as floats).

With --unverified, the sweep strips the trailer first and reads with `info --unverified`: what OpenVDB
10.0.1 alone does with damaged bytes. That run reports, it does not judge (exit 0).

usage: bitflip_sweep.py RELIEFDF FILE.vdb [--random N] [--seed S] [--jobs J] [--unverified]
prints a summary, and one line per failing flip; exit 1 if any flip failed.
"""

import argparse
import json
import os
import random
import re
import struct
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

TRAILER_BYTES = 88
SANITIZER_REPORT = re.compile(rb"ERROR: AddressSanitizer|ERROR: LeakSanitizer|runtime error:|WARNING: MemorySanitizer")


def metadata_blocks(data):
    """(start, end) of every OpenVDB MetaMap in the stream: a u32 count, then per entry a u32-length
    name, a u32-length type name and a u32-length value. Found by parsing at every offset and keeping
    the parses that consume whole plausible entries; overlapping finds are merged."""
    blocks = []
    offset = 0
    while offset + 4 <= len(data):
        count = struct.unpack_from("<I", data, offset)[0]
        end = parse_metamap(data, offset, count) if 1 <= count <= 256 else None
        if end is None:
            offset += 1
            continue
        blocks.append((offset, end))
        offset = end
    return blocks


def parse_metamap(data, offset, count):
    at = offset + 4
    for _ in range(count):
        name = read_string(data, at, 256)
        if name is None or not name[0].isascii() or not name[0].decode("ascii", "replace").isprintable():
            return None
        at = name[1]
        kind = read_string(data, at, 32)
        if kind is None or not re.fullmatch(rb"[A-Za-z_][A-Za-z0-9_]*", kind[0]):
            return None
        at = kind[1]
        value = read_string(data, at, 1 << 20)
        if value is None:
            return None
        at = value[1]
    return at


def read_string(data, at, limit):
    if at + 4 > len(data):
        return None
    length = struct.unpack_from("<I", data, at)[0]
    if length == 0 and limit < 1 << 20 or length > limit or at + 4 + length > len(data):
        return None
    return data[at + 4 : at + 4 + length], at + 4 + length


def run_measured(command, path):
    """(exit code, stdout, stderr, peak RSS in bytes) of `command path`. GNU time measures it: a child
    forked from this (large) Python process would count Python's own pages in its ru_maxrss, which
    survives exec."""
    peak_file = path + ".peak"
    result = subprocess.run(["/usr/bin/time", "-f", "%x %M", "-o", peak_file] + command + [path], capture_output=True)
    with open(peak_file) as f:
        report = f.read()
    status, kilobytes = report.split()[-2:]
    signal = re.search(r"terminated by signal (\d+)", report)
    code = -int(signal.group(1)) if signal else int(status)
    return code, result.stdout, result.stderr, int(kilobytes) * 1024


def without_path(info_json):
    j = json.loads(info_json)
    j.pop("file", None)
    return j


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("reliefdf")
    parser.add_argument("file")
    parser.add_argument("--random", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--memory-factor", type=float, default=4.0,
                        help="peak memory bound in honest sizes; 0: not judged (sanitizer builds)")
    parser.add_argument("--unverified", action="store_true")
    parser.add_argument("--stride", type=int, default=1, help="flip every STRIDE-th header/metadata byte only")
    args = parser.parse_args()

    original = open(args.file, "rb").read()
    if original[-16:] != b"RELIEFDF-TRAILER":
        sys.exit(f"{args.file} has no integrity trailer; sweep a file reliefdf wrote")
    command = [os.path.abspath(args.reliefdf), "info", "--json"] + (["--unverified"] if args.unverified else [])
    payload = original[:-TRAILER_BYTES]
    subject = payload if args.unverified else original

    work = tempfile.mkdtemp(prefix="reliefdf-bitflip-")
    reference_path = os.path.join(work, "reference.vdb")
    with open(reference_path, "wb") as f:
        f.write(subject)
    code, out, err, _ = run_measured(command, reference_path)
    if code != 0:
        sys.exit(f"the unflipped file does not read: {err.decode(errors='replace').strip()}")
    reference = without_path(out)
    honest = sum(reference["width"] * reference["height"] * reference["slices"] * 4 for _ in reference["grids"])
    honest += reference["width"] * reference["height"] * 4 * (reference["surface_samples"] > 0)
    # The baseline: a run that loads and initialises everything, OpenSSL's SHA-256 included, and refuses
    # a file of nothing but the trailer.
    baseline_path = os.path.join(work, "trailer-only.vdb")
    with open(baseline_path, "wb") as f:
        f.write(original[-TRAILER_BYTES:])
    _, _, _, baseline = run_measured(command, baseline_path)

    blocks = metadata_blocks(payload)
    header_end = blocks[0][0] if blocks else 64  # the file header precedes the file metadata
    targeted = set(range(header_end))
    for start, end in blocks:
        targeted.update(range(start, end))
    if not args.unverified:
        targeted.update(range(len(payload), len(original)))
    rng = random.Random(args.seed)
    rest = [n for n in range(len(payload)) if n not in targeted]
    flips = [(n, rng.randrange(8)) for n in sorted(targeted)[:: args.stride]]
    flips += [(n, rng.randrange(8)) for n in rng.sample(rest, min(args.random, len(rest)))]

    def one(job):
        index, (offset, bit) = job
        flipped = bytearray(subject)
        flipped[offset] ^= 1 << bit
        path = os.path.join(work, f"flip{index % (4 * args.jobs)}.vdb")
        with open(path, "wb") as f:
            f.write(flipped)
        code, out, err, peak = run_measured(command, path)
        problem = None
        if SANITIZER_REPORT.search(err):
            problem = "sanitizer report"
        elif code == 1:
            if err.count(b"\n") != 1:
                problem = "exit 1 without exactly one line"
        elif code == 0:
            try:
                if without_path(out) != reference:
                    problem = "exit 0 with different data"
            except ValueError:
                problem = "exit 0 without JSON"
        else:
            problem = f"exit {code}" + (" (signal)" if code < 0 else "")
        excess = max(0, peak - baseline)
        if problem is None and args.memory_factor > 0 and excess > args.memory_factor * honest:
            problem = f"peak memory {excess / 2**20:.1f} MiB over the baseline"
        return offset, bit, code, excess, problem, err.decode(errors="replace").strip().split("\n")[0][:160]

    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(one, enumerate(flips)))

    codes = {}
    for _, _, code, _, _, _ in results:
        codes[code] = codes.get(code, 0) + 1
    failures = [r for r in results if r[4] is not None]
    worst = max(results, key=lambda r: r[3])
    swept = len(sorted(targeted)[:: args.stride])
    print(f"{args.file}: {len(original)} bytes, honest size {honest} bytes; {len(flips)} flips "
          f"({swept} of {len(targeted)} header, metadata{'' if args.unverified else ' and trailer'} bytes, "
          f"{len(flips) - swept} random payload bytes){' without the trailer, --unverified' if args.unverified else ''}")
    print("exit codes: " + ", ".join(f"{code}: {count}" for code, count in sorted(codes.items())))
    print(f"largest peak memory above the baseline: {worst[3] / 2**20:.2f} MiB "
          f"({worst[3] / honest:.2f}x the honest size), flip of byte {worst[0]} bit {worst[1]}")
    kinds = {}
    for failure in failures:
        kind = re.sub(r"[\d.]+ MiB", "N MiB", failure[4])
        kinds[kind] = kinds.get(kind, 0) + 1
    print(f"failing flips: {len(failures)}" + "".join(f"; {count} {kind}" for kind, count in sorted(kinds.items())))
    for offset, bit, code, excess, problem, first in failures[:50]:
        print(f"  byte {offset} bit {bit}: {problem}; exit {code}; {first}")
    for name in os.listdir(work):
        os.unlink(os.path.join(work, name))
    os.rmdir(work)
    if args.unverified:
        return 0
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
