#!/usr/bin/env bash
# Installs every Debian 12 package reliefdf needs to build, test and benchmark.
# Idempotent: skips apt entirely when everything is already present.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libopenvdb-dev libboost-iostreams-dev   # FindOpenVDB.cmake needs Boost.Iostreams; the package omits it
  libopenexr-dev libimath-dev
  libssl-dev                              # SHA-256 (OpenSSL) of the .vdb integrity trailer
  libopenimageio-dev openimageio-tools
  libcgal-dev libgmp-dev libmpfr-dev
  libtbb-dev
  libcli11-dev nlohmann-json3-dev
  libgtest-dev
  clang libfuzzer-14-dev libclang-rt-14-dev  # scripts/fuzz.sh: libFuzzer targets
  clang-format-14                         # scripts/format.sh: the C++ style (.clang-format)
  python3-openvdb python3-numpy
  python3-dev python3-venv python3-pip    # the Python package: its extension module and the venv it is tested in
  time                                    # tests/bitflip_sweep.py measures peak memory with GNU time
  fonts-dejavu-core                       # the labels of `reliefdf compare --plot`
  libegl-dev libepoxy-dev libegl-mesa0 libgl1-mesa-dri  # reliefdf_gl: headless GL (llvmpipe without a GPU)
  libgles2                                # the GLSL ES test of the shader example (an OpenGL ES context)
  glslang-tools spirv-cross spirv-tools    # the shaders: SPIR-V, HLSL and MSL, and their validation
  chromium                                # the `reliefdf view` page's tests: WebGL2 in headless Chromium (SwiftShader)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

# Node and npm (scripts/node_deps.sh installs ktx-parse, the tests' independent KTX 2.0 reader, with
# npm): Debian's packages where no node or npm is on PATH (another build of Node brings its own npm).
command -v node >/dev/null 2>&1 || missing+=(nodejs)
command -v npm >/dev/null 2>&1 || missing+=(npm)

if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}" >&2
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
