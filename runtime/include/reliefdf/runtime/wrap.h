#pragma once
/// @file wrap.h
/// @brief How a tile continues beyond its border, and the one index rule every lookup uses.
///
/// A tile n samples wide is indexed by any integer i. Repeat tiles the plane periodically
/// (i mod n, the floor modulo); clamp repeats the border sample. The baker, the samplers, the exact
/// finish and the baselines take their indices from these functions (the AVX2 tracer kernel from
/// a vector copy of wrap_periodic), so that they agree on every seam.
#include <optional>
#include <string_view>

namespace reliefdf {

enum class WrapMode { Repeat,
                      Clamp };
std::optional<WrapMode> parse_wrap_mode(std::string_view text);
std::string_view to_string(WrapMode mode);

/// i mod n in [0, n) for any i and n > 0. Indices within a tile of the first one take no division:
/// rays and sweeps rarely stray farther.
constexpr long wrap_periodic(long i, long n) {
    if (i >= n) return i < 2 * n ? i - n : i % n;
    if (i < 0) return i >= -n ? i + n : (i % n + n) % n;
    return i;
}

/// i limited to [0, n - 1].
constexpr long clamp_index(long i, long n) { return i < 0 ? 0 : (i >= n ? n - 1 : i); }

/// The sample of a tile n wide that index i reads under `mode`.
constexpr long wrap_index(long i, long n, WrapMode mode) {
    return mode == WrapMode::Repeat ? wrap_periodic(i, n) : clamp_index(i, n);
}

}  // namespace reliefdf
