#pragma once
/// @file horizon_map.h
/// @brief Per height sample and azimuth, how high the relief rises around it: the tangent of the
/// horizon's elevation (Max 1988, "Horizon mapping: shadows for bump-mapped surfaces"; Sloan & Cohen
/// 2000, "Interactive horizon mapping"). A visibility query from a sample toward a viewer then costs
/// two lookups instead of a trace: visible iff the viewer's elevation clears the horizon.
///
/// The map stores S azimuths φ_s = 2π s / S (texel space, atan2(y, x) of the horizontal direction
/// away from the sample) and interpolates linearly between the two around a query, as a GPU's
/// filtered W x H x S texture would in one fetch. Along each stored azimuth the value is exact for the
/// triangulated surface (height_field.h) out to where no relief can rise above `min_elevation`
/// (horizon_bake.h); between azimuths it is an interpolation, so it can disagree with
/// ReliefTracer::visible near the horizon (docs/texturing.md measures how often).
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "reliefdf/runtime/direction_bins.h"
#include "reliefdf/runtime/wrap.h"

namespace reliefdf {

/// The fewest and the most azimuths a horizon map stores: 4 already interpolates across 90°, and past
/// 256 (1.4° apart) the interpolation error is far below the disagreement the stored tangents' own
/// float rounding gives.
inline constexpr int kMinHorizonSectors = 4;
inline constexpr int kMaxHorizonSectors = 256;

/// Why a horizon map of `sectors` azimuths that answers above `min_elevation` (radians) cannot be
/// made, or nullopt: a sector count outside [kMinHorizonSectors, kMaxHorizonSectors] or a min
/// elevation outside (0, 90) degrees. The one rule HorizonMap and the bakers hold a map to.
inline std::optional<std::string> horizon_parameters_problem(int sectors, double min_elevation) {
    if (sectors < kMinHorizonSectors || sectors > kMaxHorizonSectors)
        return "horizon map: " + std::to_string(sectors) + " sectors, expected " + std::to_string(kMinHorizonSectors) +
               " to " + std::to_string(kMaxHorizonSectors);
    if (!(min_elevation > 0 && min_elevation < std::numbers::pi / 2))
        return std::string("horizon map: min elevation must be in (0, 90) degrees");
    return std::nullopt;
}

/// A query direction, prepared once for many samples (every texel of one pixel's ellipse).
struct HorizonQuery {
    int sector0 = 0, sector1 = 0;  ///< the stored azimuths around the direction
    float weight1 = 0;             ///< interpolation weight of sector1
    double tan_elevation = 0;      ///< of the direction above the top plane
    bool answerable = false;       ///< false: below min_elevation (only "hidden" is certain) or not upward
};

class HorizonMap {
public:
    /// `tan_horizon` holds width x height x sectors values, one width x height layer per azimuth (sample
    /// (i, j), azimuth s at (s * height + j) * width + i: the layout of a W x H x S 3D texture), each >= 0. Throws std::invalid_argument on a
    /// mismatch, an empty shape, a sector count outside [kMinHorizonSectors, kMaxHorizonSectors], a
    /// min elevation outside (0, 90) degrees or a value that is negative or not finite.
    HorizonMap(int width, int height, int sectors, double min_elevation, WrapMode wrap, std::vector<float> tan_horizon)
        : width_(width), height_(height), sectors_(sectors), min_elevation_(min_elevation), tan_min_elevation_(std::tan(min_elevation)), wrap_(wrap), values_(std::move(tan_horizon)) {
        if (width <= 0 || height <= 0) throw std::invalid_argument("horizon map: empty shape");
        if (auto problem = horizon_parameters_problem(sectors, min_elevation)) throw std::invalid_argument(*problem);
        if (values_.size() != std::size_t(width) * std::size_t(height) * std::size_t(sectors))
            throw std::invalid_argument("horizon map: " + std::to_string(values_.size()) + " values for " +
                                        std::to_string(width) + "x" + std::to_string(height) + "x" + std::to_string(sectors));
        for (const float v : values_)
            if (!(v >= 0 && std::isfinite(v))) throw std::invalid_argument("horizon map: a value is negative or not finite");
    }

    int width() const { return width_; }
    int height() const { return height_; }
    int sectors() const { return sectors_; }
    double min_elevation() const { return min_elevation_; }  ///< radians
    WrapMode wrap() const { return wrap_; }
    const std::vector<float>& values() const { return values_; }

    /// The stored tangent at sample (i, j) (any integers, wrapped) for azimuth index s.
    float tan_horizon(long i, long j, int s) const { return values_[layer_offset(s) + sample_offset(i, j)]; }

    /// The azimuth of direction index s, radians.
    double azimuth_of(int s) const { return 2 * std::numbers::pi * s / sectors_; }

    /// Prepares a query toward `toward_viewer` (unit; upward: z < 0).
    HorizonQuery query(const Direction& toward_viewer) const {
        HorizonQuery q;
        const double horizontal = std::hypot(toward_viewer.x, toward_viewer.y);
        if (!(toward_viewer.z < 0)) return q;
        q.tan_elevation = horizontal > 0 ? -toward_viewer.z / horizontal : INFINITY;
        q.answerable = q.tan_elevation >= tan_min_elevation_;
        double phi = std::atan2(toward_viewer.y, toward_viewer.x);
        if (phi < 0) phi += 2 * std::numbers::pi;
        const double position = phi / (2 * std::numbers::pi) * sectors_;
        const int below = std::min(sectors_ - 1, int(position));
        q.sector0 = below;
        q.sector1 = (below + 1) % sectors_;
        q.weight1 = float(position - below);
        return q;
    }

    /// Whether sample (i, j) sees along the query's direction over the relief; nullopt when the map
    /// cannot tell (ask ReliefTracer::visible instead): the direction is not upward, or it lies below the
    /// minimum elevation and above the stored horizon (which, computed only out to where nothing rises
    /// above the minimum elevation, is a lower bound of the true one there).
    std::optional<bool> visible(long i, long j, const HorizonQuery& q) const {
        if (!(q.tan_elevation > 0)) return std::nullopt;
        const std::size_t at = sample_offset(i, j);
        const float h = values_[layer_offset(q.sector0) + at] * (1 - q.weight1) + values_[layer_offset(q.sector1) + at] * q.weight1;
        if (q.tan_elevation > double(h)) return q.answerable ? std::optional<bool>(true) : std::nullopt;
        return false;
    }

private:
    std::size_t sample_offset(long i, long j) const {
        return std::size_t(wrap_index(j, height_, wrap_)) * std::size_t(width_) + std::size_t(wrap_index(i, width_, wrap_));
    }
    std::size_t layer_offset(int s) const { return std::size_t(s) * std::size_t(width_) * std::size_t(height_); }

    int width_, height_, sectors_;
    double min_elevation_, tan_min_elevation_;
    WrapMode wrap_;
    std::vector<float> values_;
};

}  // namespace reliefdf
