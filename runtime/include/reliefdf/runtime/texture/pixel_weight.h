#pragma once
/// @file pixel_weight.h
/// @brief The Gaussian pixel model's weight of a texel inside a pixel's footprint ellipse, and the
/// four ways of evaluating it that bench_texture compares.
///
/// A pixel is modelled as an isotropic screen-space Gaussian of standard deviation σ (default 1/2
/// pixel), cut off at 2σ. Carried into texture space by the screen-to-texture Jacobian J it becomes
/// the anisotropic Gaussian of Romanyuk & Dudnyk 2017 (NOTES.md item 5),
///   W = exp(-1/2 [(U cos θ + V sin θ)^2 / σ1^2 + (V cos θ - U sin θ)^2 / σ2^2]),
/// whose axes σ1, σ2 and angle θ are those of the footprint ellipse (σ1 = a/2, σ2 = b/2 for the
/// cut-off ellipse's semi-axes a, b). In terms of that ellipse's normalised quadratic form
/// Q = [U V] Σ^-1 [U V]^T (Q = 1 on the ellipse; Heckbert's (A U^2 + B U V + C V^2) / F),
/// W = exp(-2 Q). The weight used is W minus its value on the ellipse, exp(-2 Q) - exp(-2), so that
/// it falls to 0 where the ellipse cuts it off (pbrt-v4's EWA does the same): a texel entering the
/// footprint then adds nothing at first, instead of jumping in at e^-2 of the centre's weight, which
/// measurably aliases (docs/texturing.md).
#include <array>
#include <cmath>
#include <optional>
#include <string_view>

namespace reliefdf {

enum class PixelWeight {
    Exp,                 ///< exp(-2 Q) - exp(-2) per texel: the definition
    Power8,              ///< (1 - Q/4)^8 - (3/4)^8: the paper's power-8 polynomial, exp(-y) ~ (1 - y/8)^8
    QuadraticFormTable,  ///< a 1D table on Q (pbrt-v4's and Mesa's EWA)
    WeightMap2D,         ///< the paper's precomputed weight map, indexed by the ellipse-frame (U', V')
};
std::optional<PixelWeight> parse_pixel_weight(std::string_view text);
std::string_view to_string(PixelWeight weight);

/// The weight as a function of Q in [0, 1) and of the ellipse-frame coordinates p = U'/a, q = V'/b
/// (p^2 + q^2 = Q). Tables are built once, at first use.
class GaussianPixelWeight {
public:
    static constexpr int kTableSize = 1024;                          ///< entries of the 1D table over Q in [0, 1)
    static constexpr int kWeightMapSize = 64;                        ///< the 2D map's side over (p, q) in [-1, 1]^2
    static constexpr double kExpMinus2 = 0.1353352832366127;         ///< exp(-2)
    static constexpr double kThreeQuartersTo8 = 0.1001129150390625;  ///< (3/4)^8

    /// exp(-2 Q) - exp(-2): 1 - e^-2 at the centre, 0 on the ellipse.
    static double exact(double q_form) { return std::exp(-2.0 * q_form) - kExpMinus2; }
    /// (1 - Q/4)^8 - (3/4)^8.
    static double power8(double q_form) {
        const double base = 1.0 - q_form * 0.25;
        const double b2 = base * base, b4 = b2 * b2;
        return b4 * b4 - kThreeQuartersTo8;
    }
    /// The 1D table, nearest entry; Q in [0, 1).
    static float from_table(double q_form) { return table()[std::size_t(q_form * kTableSize)]; }
    /// The 2D weight map, nearest entry; p, q in (-1, 1).
    static float from_weight_map(double p, double q) {
        const auto index = [](double c) { return std::size_t((c + 1.0) * (0.5 * kWeightMapSize)); };
        return weight_map()[index(q) * kWeightMapSize + index(p)];
    }

    static const std::array<float, kTableSize>& table();
    static const std::array<float, kWeightMapSize * kWeightMapSize>& weight_map();
};

}  // namespace reliefdf
