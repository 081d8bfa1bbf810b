"""reliefdf.psnr and reliefdf.ssim (the eval library's image metrics) against the definitions: the PSNR
of a known mean squared error, and SSIM window by window from Wang et al. 2004 (weighted means, then
centred second moments), written here without the library's separable blur."""
import math

import numpy as np
import pytest

import reliefdf


def images(height=21, width=26, channels=3, seed=1):
    random = np.random.default_rng(seed)
    j, i = np.mgrid[0:height, 0:width]
    base = 0.5 + 0.4 * np.sin(0.3 * i + 0.2 * j)[..., None] + 0.05 * np.arange(channels) + (i > width // 2)[..., None] * 0.2
    a = base + random.uniform(-0.15, 0.15, (height, width, channels))
    b = 0.5 * (a + np.roll(a, 1, axis=1)) + 0.05 + random.uniform(-0.1, 0.1, a.shape)
    return a, b


def brute_force_ssim(a, b, sigma=1.5, radius=5, srgb=False, inside=True, mask=None):
    def luma(image):
        y = np.clip(np.nan_to_num(image[..., :3], nan=0.0, posinf=1.0, neginf=0.0), 0, 1) @ [0.2126, 0.7152, 0.0722]
        return np.where(y <= 0.0031308, 12.92 * y, 1.055 * np.power(y, 1 / 2.4) - 0.055) if srgb else y

    x, y = luma(a), luma(b)
    height, width = x.shape
    keep = np.ones((height, width), bool) if mask is None else mask
    c1, c2 = 0.01 ** 2, 0.03 ** 2
    values = []
    for py in range(height):
        for px in range(width):
            whole = radius <= px < width - radius and radius <= py < height - radius
            if (inside and not whole) or not keep[py, px]:
                continue
            w, xs, ys = [], [], []
            for dy in range(-radius, radius + 1):
                for dx in range(-radius, radius + 1):
                    qx, qy = px + dx, py + dy
                    if 0 <= qx < width and 0 <= qy < height and keep[qy, qx]:
                        w.append(math.exp(-(dx * dx + dy * dy) / (2 * sigma * sigma)))
                        xs.append(x[qy, qx])
                        ys.append(y[qy, qx])
            w = np.array(w) / sum(w)
            xs, ys = np.array(xs), np.array(ys)
            mx, my = w @ xs, w @ ys
            vx, vy, cxy = w @ (xs - mx) ** 2, w @ (ys - my) ** 2, w @ ((xs - mx) * (ys - my))
            values.append((2 * mx * my + c1) * (2 * cxy + c2) / ((mx * mx + my * my + c1) * (vx + vy + c2)))
    return float(np.mean(values))


def test_ssim_matches_a_window_by_window_computation_with_whole_windows():
    a, b = images()
    expected = brute_force_ssim(a, b)
    assert 0.2 < expected < 0.95
    assert reliefdf.ssim(a, b) == pytest.approx(expected, abs=1e-12)


def test_ssim_with_clipped_windows_a_mask_and_srgb_luminance_matches_a_window_by_window_computation():
    a, b = images(height=17, width=23, channels=4, seed=2)
    j, i = np.mgrid[0:17, 0:23]
    mask = j > 3 + i // 3
    expected = brute_force_ssim(a, b, sigma=1.2, radius=4, srgb=True, inside=False, mask=mask)
    assert abs(expected - brute_force_ssim(a, b, sigma=1.2, radius=4, srgb=False, inside=False, mask=mask)) > 1e-3
    got = reliefdf.ssim(a, b, mask=mask, luminance="srgb", windows="clipped", sigma=1.2, radius=4)
    assert got == pytest.approx(expected, abs=1e-12)


def test_psnr_is_ten_log10_of_one_over_the_mean_squared_error_of_the_clamped_channels():
    a = np.full((2, 4, 3), 0.5)
    b = np.full((2, 4, 3), 0.6)
    assert reliefdf.psnr(a, b) == pytest.approx(20.0, abs=1e-12)
    b[0, 0, 0] = 7.0  # clamped to 1: an error of 0.5
    a[1, 1, 2], b[1, 1, 2] = 0.8, np.inf  # 'clamp': inf is 1, an error of 0.2; 'zero': inf is 0, an error of 0.8
    clamp = (22 * 0.01 + 0.25 + 0.04) / 24
    zero = (22 * 0.01 + 0.25 + 0.64) / 24
    assert reliefdf.psnr(a, b) == pytest.approx(10 * math.log10(1 / clamp), abs=1e-12)
    assert reliefdf.psnr(a, b, nonfinite="zero") == pytest.approx(10 * math.log10(1 / zero), abs=1e-12)
    assert reliefdf.psnr(a, a) == math.inf
    mask = np.ones((2, 4), bool)
    mask[0, 0] = mask[1, 1] = False
    assert reliefdf.psnr(a, b, mask=mask) == pytest.approx(20.0, abs=1e-12)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda a: reliefdf.psnr(a, a[:, :-1]), "the image is 26x21, the reference 25x21"),
        (lambda a: reliefdf.psnr(a[..., :2], a[..., :2]), "image must have shape (height, width, channels)"),
        (lambda a: reliefdf.ssim(a[..., 0], a[..., 0]), "image must have shape (height, width, channels)"),
        (lambda a: reliefdf.psnr(a, "text"), "reference must be an array of numbers"),
        (lambda a: reliefdf.psnr(a, a, mask=np.ones((3, 3), bool)), "mask must have shape (21, 26)"),
        (lambda a: reliefdf.psnr(a, a, nonfinite="nan"), "nonfinite: 'nan' is not clamp or zero"),
        (lambda a: reliefdf.ssim(a, a, luminance="gamma"), "luminance: 'gamma' is not linear or srgb"),
        (lambda a: reliefdf.ssim(a, a, windows="valid"), "windows: 'valid' is not inside or clipped"),
        (lambda a: reliefdf.ssim(a, a, sigma=0.0), "sigma must be positive and finite"),
    ],
)
def test_bad_arguments_raise_value_error(call, message):
    a, _ = images()
    with pytest.raises(ValueError) as error:
        call(a)
    assert message in str(error.value) and "\n" not in str(error.value)
