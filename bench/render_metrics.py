"""Image helpers shared by the render bench scripts: reading an image as float through oiiotool,
PSNR and SSIM against a reference, and the machine header (machine_info.py).

Images are read with `oiiotool --dumpdata` (OpenImageIO's command-line tool prints every pixel value as
text), so only numpy is needed for them: no OpenImageIO Python bindings, no EXR module. PSNR and SSIM
are the reliefdf package's (reliefdf.psnr, reliefdf.ssim: the C++ implementation bench_texture uses
too): the installed package, else the one a build configured with -DRELIEFDF_PYTHON_MODULE=ON holds in
build/python/package.
"""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine_info import cpu_model, git_revision, load_average, usable_cores  # noqa: E402,F401 (re-exported)

ROOT = Path(__file__).resolve().parent.parent

_HEADER = re.compile(r":\s*(\d+)\s*x\s*(\d+),\s*(\d+)\s*channel")
_COMMENT = re.compile(r"/\*.*?\*/", re.S)
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?(?:nan|inf)", re.I)


def read_image(path: Path | str, oiiotool: str = "oiiotool") -> np.ndarray:
    """The image as float64, shape (height, width, channels), row 0 at the top, holding the file's
    stored values (linear floats for EXR, 0..255 for an 8-bit PNG); NaN and inf come through as such."""
    out = subprocess.run([oiiotool, "--dumpdata:C=img", str(path)], check=True, capture_output=True, text=True).stdout
    header = _HEADER.search(out)
    if not header:
        raise RuntimeError(f"oiiotool --dumpdata: no image header for {path}")
    width, height, channels = (int(g) for g in header.groups())
    body = _COMMENT.sub(" ", out[out.index("{"):])
    values = np.array([float(v) for v in _NUMBER.findall(body)])
    if values.size != width * height * channels:
        raise RuntimeError(f"oiiotool --dumpdata: {values.size} values for a {width}x{height}x{channels} image ({path})")
    return values.reshape(height, width, channels)


def nonfinite_pixels(image: np.ndarray) -> int:
    """Pixels with a NaN or infinite channel."""
    return int((~np.isfinite(image[..., :3])).any(axis=-1).sum())


def _reliefdf():
    """The reliefdf package: the installed one, else build/python/package of this tree."""
    try:
        import reliefdf
    except ImportError:
        package = ROOT / "build" / "python" / "package"
        if str(package) not in sys.path:
            sys.path.insert(0, str(package))
        try:
            import reliefdf
        except ImportError as error:
            raise ImportError("the PSNR and SSIM of the render benches are the reliefdf package's: install it "
                              "(docs/python.md), or configure build/ with -DRELIEFDF_PYTHON_MODULE=ON "
                              f"(docs/developing.md) so that {package} holds it") from error
    return reliefdf


def psnr(image: np.ndarray, reference: np.ndarray) -> float:
    """PSNR in dB of linear RGB clamped to [0, 1] (peak 1; NaN counts as 0, +inf and -inf clamp to 1
    and 0), mean squared error over all pixels and channels; inf for identical images."""
    return _reliefdf().psnr(image, reference)


def ssim(image: np.ndarray, reference: np.ndarray, sigma: float = 1.5, radius: int = 5) -> float:
    """Mean SSIM (Wang, Bovik, Sheikh, Simoncelli 2004) of the Rec. 709 luminance of two linear RGB images
    clamped as for psnr(): Gaussian window sigma 1.5 truncated to 11x11, K1 = 0.01, K2 = 0.03, dynamic
    range 1, averaged over the positions where the window lies inside the image."""
    return _reliefdf().ssim(image, reference, sigma=sigma, radius=radius)


def stale_binary(exe: Path) -> bool:
    """True if a runtime, bake or CLI source is newer than the binary (the numbers would not be the tree's)."""
    sources = [f for d in ("bake", "runtime", "cli") for f in (ROOT / d).rglob("*") if f.suffix in (".cpp", ".h")]
    return any(f.stat().st_mtime > exe.stat().st_mtime for f in sources)
