#include "reliefdf/runtime/direction_bins.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace reliefdf {
namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;

double angle_between(const Direction& a, const Direction& b) {
    return std::acos(std::clamp(a.x * b.x + a.y * b.y + a.z * b.z, -1.0, 1.0));
}

bool spans_all_azimuths(double phi0, double phi1) { return phi1 - phi0 >= kTwoPi - 1e-12; }

}  // namespace

double polar_angle(const Direction& d) { return std::atan2(std::hypot(d.x, d.y), d.z); }

double azimuth(const Direction& d) {
    const double phi = std::atan2(d.y, d.x);
    return phi < 0 ? phi + kTwoPi : phi;
}

Direction direction_from_angles(double theta, double phi) {
    return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}

Direction sample_patch_direction(const DirectionPatch& patch, double u_polar, double u_azimuth) {
    const double c = std::cos(patch.theta1) + u_polar * (std::cos(patch.theta0) - std::cos(patch.theta1));
    return direction_from_angles(std::acos(c), patch.phi0 + u_azimuth * (patch.phi1 - patch.phi0));
}

Direction sample_cone_direction(double max_angle, double u_polar, double u_azimuth) {
    return sample_patch_direction({0, max_angle, 0, kTwoPi, {}, 0}, u_polar, u_azimuth);
}

DirectionPatch make_patch(double theta0, double theta1, double phi0, double phi1) {
    DirectionPatch p{theta0, theta1, phi0, phi1, {}, 0};
    if (theta0 <= 0 && spans_all_azimuths(phi0, phi1)) {
        p.centre = {0, 0, 1};
        p.half_angle = theta1;
    } else {
        // For a fixed theta the angle to the centre grows with |phi - phi_c| (up to pi); for a fixed
        // phi, cos(angle) = A cos(theta) + B sin(theta) is unimodal on the band. So the largest
        // angle over the patch is at one of its four corners.
        p.centre = direction_from_angles(0.5 * (theta0 + theta1), 0.5 * (phi0 + phi1));
        for (double t : {theta0, theta1})
            for (double f : {phi0, phi1}) p.half_angle = std::max(p.half_angle, angle_between(p.centre, direction_from_angles(t, f)));
    }
    p.half_angle += 1e-9;  // acos rounding
    return p;
}

std::vector<DirectionPatch> subdivide(const DirectionPatch& patch, double step) {
    std::vector<DirectionPatch> out;
    const int rings = std::max(1, int(std::ceil((patch.theta1 - patch.theta0) / step - 1e-9)));
    const double width = patch.phi1 - patch.phi0;
    for (int r = 0; r < rings; ++r) {
        const double t0 = patch.theta0 + (patch.theta1 - patch.theta0) * r / rings;
        const double t1 = patch.theta0 + (patch.theta1 - patch.theta0) * (r + 1) / rings;
        if (t0 <= 0 && spans_all_azimuths(patch.phi0, patch.phi1)) {
            out.push_back(make_patch(t0, t1, patch.phi0, patch.phi1));  // the polar cap
            continue;
        }
        // Sectors at most `step` of arc wide at the ring's widest (theta1) and at most 90 degrees.
        const int sectors = std::max({1, int(std::ceil(width * std::sin(t1) / step - 1e-9)),
                                      int(std::ceil(width / (0.5 * std::numbers::pi) - 1e-9))});
        for (int s = 0; s < sectors; ++s)
            out.push_back(make_patch(t0, t1, patch.phi0 + width * s / sectors, patch.phi0 + width * (s + 1) / sectors));
    }
    return out;
}

std::optional<BandSpacing> parse_band_spacing(std::string_view text) {
    if (text == "equal") return BandSpacing::Equal;
    if (text == "grazing") return BandSpacing::Grazing;
    return std::nullopt;
}

std::string_view to_string(BandSpacing spacing) { return spacing == BandSpacing::Equal ? "equal" : "grazing"; }

double ConeBinning::band_edge(int b) const {
    if (b >= bands) return max_angle;
    if (spacing == BandSpacing::Equal) return max_angle * b / bands;
    return std::acos(std::pow(std::cos(max_angle), double(b) / bands));
}

DirectionPatch ConeBinning::bin(int index) const {
    const int band = index / sectors, sector = index % sectors;
    return make_patch(band_edge(band), band_edge(band + 1), kTwoPi * sector / sectors, kTwoPi * (sector + 1) / sectors);
}

int ConeBinning::bin_of(const Direction& d) const {
    const double theta = polar_angle(d);
    if (!(theta <= max_angle)) return -1;
    // The inverse of band_edge; a direction within rounding of an edge may land in either band,
    // which the patches' rounded-up half-angles cover.
    const double position = spacing == BandSpacing::Equal ? theta / max_angle
                                                          : std::log(std::cos(theta)) / std::log(std::cos(max_angle));
    const int band = std::clamp(int(position * bands), 0, bands - 1);
    const int sector = std::min(sectors - 1, int(azimuth(d) / kTwoPi * sectors));
    return band * sectors + sector;
}

double SweepDirections::max_half_angle() const {
    double a = 0;
    for (const DirectionPatch& p : patches) a = std::max(a, p.half_angle);
    return a;
}

SweepDirections make_sweep_directions(const ConeBinning& binning, int target) {
    auto build = [&](double step) {
        SweepDirections s;
        s.step = step;
        for (int b = 0; b < binning.count(); ++b)
            for (const DirectionPatch& p : subdivide(binning.bin(b), step)) {
                s.patches.push_back(p);
                s.patch_bin.push_back(b);
            }
        return s;
    };
    // The count falls (nearly monotonically) as the step grows: bisect for the largest step that
    // still gives `target` patches; `lo` always satisfies it.
    double lo = 1e-4, hi = binning.max_angle;
    if (int(build(hi).patches.size()) >= target) return build(hi);
    for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (int(build(mid).patches.size()) >= target ? lo : hi) = mid;
    }
    return build(lo);
}

}  // namespace reliefdf
