#!/usr/bin/env bash
# Makes the venv the Python package is built and tested in (idempotent): VENV from /usr/bin/python3
# with --system-site-packages (Debian's numpy and pyopenvdb), with python/requirements.txt in it.
# Usage: scripts/python_venv.sh VENV
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$1"
[ -x "$venv/bin/python" ] || /usr/bin/python3 -m venv --system-site-packages "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check -r "$root/python/requirements.txt"
