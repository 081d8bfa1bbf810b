"""Image helpers shared by the render bench scripts: reading an image as float through oiiotool,
PSNR and SSIM against a reference, and the machine header (machine_info.py).

Images are read with `oiiotool --dumpdata` (OpenImageIO's command-line tool prints every pixel value as
text), so only numpy is needed on the Python side: no OpenImageIO Python bindings, no EXR module.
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


def clamped(image: np.ndarray) -> np.ndarray:
    """Linear RGB clamped to [0, 1]; NaN counts as 0 (count those pixels with nonfinite_pixels)."""
    return np.clip(np.nan_to_num(image[..., :3], nan=0.0, posinf=1.0, neginf=0.0), 0.0, 1.0)


def nonfinite_pixels(image: np.ndarray) -> int:
    """Pixels with a NaN or infinite channel."""
    return int((~np.isfinite(image[..., :3])).any(axis=-1).sum())


def psnr(image: np.ndarray, reference: np.ndarray) -> float:
    """PSNR in dB of linear RGB clamped to [0, 1] (peak 1), mean squared error over all pixels and
    channels; inf for identical images."""
    a = clamped(image)
    b = clamped(reference)
    mse = float(np.mean((a - b) ** 2))
    return float("inf") if mse == 0 else 10.0 * np.log10(1.0 / mse)


def luminance(image: np.ndarray) -> np.ndarray:
    """Rec. 709 luminance of linear RGB clamped to [0, 1] (as clamped())."""
    return clamped(image) @ np.array([0.2126, 0.7152, 0.0722])


def _gaussian_valid(image: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """Separable 2D filtering, 'valid' region only (no padding): each output sees a full window."""
    k = kernel.size
    rows = np.lib.stride_tricks.sliding_window_view(image, k, axis=1) @ kernel
    return np.lib.stride_tricks.sliding_window_view(rows, k, axis=0) @ kernel


def ssim(image: np.ndarray, reference: np.ndarray, sigma: float = 1.5, radius: int = 5) -> float:
    """Mean SSIM (Wang, Bovik, Sheikh, Simoncelli 2004) of the luminance of two linear RGB images:
    Gaussian window sigma 1.5 truncated to 11x11 and normalised, K1 = 0.01, K2 = 0.03, dynamic range 1,
    averaged over the positions where the window lies inside the image."""
    x, y = luminance(image), luminance(reference)
    t = np.arange(-radius, radius + 1, dtype=np.float64)
    kernel = np.exp(-0.5 * (t / sigma) ** 2)
    kernel /= kernel.sum()
    c1, c2 = (0.01 * 1.0) ** 2, (0.03 * 1.0) ** 2
    mx, my = _gaussian_valid(x, kernel), _gaussian_valid(y, kernel)
    sxx = _gaussian_valid(x * x, kernel) - mx * mx
    syy = _gaussian_valid(y * y, kernel) - my * my
    sxy = _gaussian_valid(x * y, kernel) - mx * my
    s = ((2 * mx * my + c1) * (2 * sxy + c2)) / ((mx * mx + my * my + c1) * (sxx + syy + c2))
    return float(s.mean())


def stale_binary(exe: Path) -> bool:
    """True if a runtime, bake or CLI source is newer than the binary (the numbers would not be the tree's)."""
    sources = [f for d in ("bake", "runtime", "cli") for f in (ROOT / d).rglob("*") if f.suffix in (".cpp", ".h")]
    return any(f.stat().st_mtime > exe.stat().st_mtime for f in sources)
