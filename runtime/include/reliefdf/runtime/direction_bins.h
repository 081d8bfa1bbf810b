#pragma once
/// @file direction_bins.h
/// @brief The cone of admissible view directions and its bins (polar bands x azimuth sectors),
/// shared by the baker (which sweeps along bin centres) and the runtime (which picks a directional
/// cone map from a ray's direction).
///
/// Directions are unit vectors in texel space with z pointing down (into the relief). The polar
/// angle theta is measured from the downward normal (0 = straight down); the azimuth phi =
/// atan2(y, x) in [0, 2 pi). A ray is admissible when theta <= max_angle (Romanyuk & Dudnyk's
/// refined map, docs/algorithms.md "Definition").
#include <optional>
#include <random>
#include <string_view>
#include <vector>

#include "reliefdf/runtime/angles.h"

namespace reliefdf {

struct Direction {
    double x = 0, y = 0, z = 1;
};

/// Polar angle (radians from the downward normal) and azimuth in [0, 2 pi) of a downward direction.
double polar_angle(const Direction& d);
double azimuth(const Direction& d);
Direction direction_from_angles(double theta, double phi);

/// A lat-long patch of downward directions: theta in [theta0, theta1], phi in [phi0, phi1].
struct DirectionPatch {
    double theta0 = 0, theta1 = 0, phi0 = 0, phi1 = 0;
    /// The direction a sweep follows for this patch.
    Direction centre;
    /// Largest angle between `centre` and any direction of the patch (radians, rounded up).
    double half_angle = 0;
};

/// A direction distributed uniformly over the solid angle of the patch's theta and phi ranges (cos
/// theta uniform, phi uniform), from two numbers uniform in [0, 1). Only the ranges are used.
Direction sample_patch_direction(const DirectionPatch& patch, double u_polar, double u_azimuth);
/// The same over the whole cone theta <= max_angle: how `reliefdf compare`, the benchmarks and the
/// tests draw view rays.
Direction sample_cone_direction(double max_angle, double u_polar, double u_azimuth);
/// The same with the two numbers drawn from `rng`, polar first.
template <class UniformRandomBitGenerator>
Direction sample_patch_direction(const DirectionPatch& patch, UniformRandomBitGenerator& rng) {
    std::uniform_real_distribution<double> u(0, 1);
    const double u_polar = u(rng);
    return sample_patch_direction(patch, u_polar, u(rng));
}
template <class UniformRandomBitGenerator>
Direction sample_cone_direction(double max_angle, UniformRandomBitGenerator& rng) {
    std::uniform_real_distribution<double> u(0, 1);
    const double u_polar = u(rng);
    return sample_cone_direction(max_angle, u_polar, u(rng));
}

/// theta0 <= theta1 < pi/2, phi1 - phi0 <= 2 pi. A patch that touches the pole and spans all
/// azimuths is centred on the pole; otherwise on its (theta, phi) midpoint, which needs
/// phi1 - phi0 <= pi for the corner bound on half_angle to hold.
DirectionPatch make_patch(double theta0, double theta1, double phi0, double phi1);

/// Splits a patch into patches at most `step` radians across in theta and (at their widest) in
/// azimuthal arc, so that sweeping their centres with their half-angles covers the patch.
std::vector<DirectionPatch> subdivide(const DirectionPatch& patch, double step);

/// How the polar bands of a ConeBinning divide [0, max_angle].
enum class BandSpacing {
    Equal,  ///< equal angles: band b spans max_angle * [b, b + 1] / bands
    /// Equal ratios of 1 / cos theta: band b ends where 1 / cos theta = (1 / cos max_angle)^((b + 1) / bands).
    /// Over flat ground h deep a ray's free length is h / cos theta, and a band's map can store no
    /// more than its least grazing edge allows; these edges give every band the same worst ratio
    /// between what it stores and what its rays have, where equal angles leave the grazing band the
    /// worst (docs/algorithms.md, "Band spacing for grazing rays").
    Grazing,
};
std::optional<BandSpacing> parse_band_spacing(std::string_view text);  ///< "equal", "grazing"
std::string_view to_string(BandSpacing spacing);

/// The cone theta <= max_angle cut into `bands` polar bands (spaced by `spacing`) times `sectors`
/// equal azimuth sectors; bin index = band * sectors + sector. bands = sectors = 1 is the whole cone.
struct ConeBinning {
    double max_angle = radians(80);  ///< radians, in (0, pi/2)
    int bands = 1;
    int sectors = 1;
    BandSpacing spacing = BandSpacing::Equal;

    int count() const { return bands * sectors; }
    /// The polar angle where band b starts (b = bands: max_angle), radians.
    double band_edge(int b) const;
    DirectionPatch bin(int index) const;
    /// The bin of a direction inside the cone; directions on a boundary go to the higher bin,
    /// theta = max_angle to the last band. Returns -1 for directions outside the cone.
    int bin_of(const Direction& d) const;
};

/// Patches covering the whole binning, grouped by bin (patch_bin[i] is the bin of patches[i]),
/// with the largest step (found by bisection) that yields at least `target` patches in total.
struct SweepDirections {
    std::vector<DirectionPatch> patches;
    std::vector<int> patch_bin;
    double step = 0;  ///< radians
    double max_half_angle() const;
};
SweepDirections make_sweep_directions(const ConeBinning& binning, int target);

}  // namespace reliefdf
