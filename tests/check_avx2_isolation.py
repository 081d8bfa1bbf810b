#!/usr/bin/env python3
"""Checks that only the batch tracer's AVX2 kernel uses 256-bit (ymm/zmm) registers in the runtime
library: everything else must run on any x86-64, since the kernel is chosen at run time.

Usage: check_avx2_isolation.py LIBRARY"""
import re
import subprocess
import sys

lib = sys.argv[1]
out = subprocess.run(["objdump", "-d", "--no-show-raw-insn", lib], check=True, capture_output=True, text=True).stdout
users, function = set(), None
for line in out.splitlines():
    m = re.match(r"^[0-9a-f]+ <(.+)>:$", line)
    if m:
        function = m.group(1)
    elif function and re.search(r"%[yz]mm\d", line):
        users.add(function)
allowed = {f for f in users if "step_rays_avx2" in f}
if not allowed:
    sys.exit(f"{lib}: no AVX2 kernel found (step_rays_avx2 uses no ymm registers?)")
if users - allowed:
    sys.exit(f"{lib}: AVX code outside the kernel: {sorted(users - allowed)}")
print(f"{lib}: ymm/zmm only in {sorted(allowed)}")
