#!/usr/bin/env bash
# The main job: set up, build, bake the default sample height map and describe the result.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/build.sh" "$root/build"
mkdir -p "$root/build/out"
"$root/build/cli/reliefdf" bake "$root/data/bricks.png" -o "$root/build/out/bricks.vdb"
"$root/build/cli/reliefdf" info "$root/build/out/bricks.vdb"
