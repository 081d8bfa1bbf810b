#pragma once
/// @file relaxed_cone_trace.h
/// @brief Baseline: relaxed cone stepping (F. Policarpo & M. M. Oliveira, "Relaxed Cone Stepping for
/// Relief Mapping", GPU Gems 3, ch. 18, 2007; its ray-intersection shader): a fixed number of cone
/// steps through a relaxed cone map, then a binary search. The map is baked by
/// bake/include/reliefdf/bake/relaxed_cone_map.h (definition there); the runtime takes it as plain
/// ratios so that it does not depend on the baker.
///
/// One cone step, at ray depth z over the point q: with the surface depth D = depth(q) (the
/// triangulated surface, height_field.h), the height h = max(0, D - z) above it, the cone ratio c at
/// q and the ray's slope rho = tan(theta) = |d.xy| / d.z, the ray meets the boundary of the cone whose
/// apex is the surface point under q after a depth advance of c h / (rho + c) (the chapter's
/// `cone_ratio * height / (dist + cone_ratio)`). A ray at or below the surface (h = 0) does not move,
/// so the stepping stops there (the chapter's fixed loop keeps running without moving).
///
/// The binary search (the chapter's): `binary_steps` halvings of a range, moving forward while the
/// ray is above the surface and back otherwise; the result is the last midpoint. The chapter
/// searches the whole traversed segment [0, t] (WholeRay); LastStep searches only the last cone step
/// that moved, the one that crossed the surface if any did, which is finer for the same fetches.
#include <vector>

#include "reliefdf/runtime/direction_bins.h"
#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/relief_tracer.h"

namespace reliefdf {

/// How the cone map is read between texel centres.
enum class ConeLookup {
    Bilinear,  ///< bilinear blend of the 4 surrounding texels (the chapter's linear texture filter)
    Nearest,   ///< the texel whose centre is nearest
};

enum class ConeSearchRange {
    WholeRay,  ///< the chapter's listing: binary search over [0, t] of the whole traversed ray
    LastStep,  ///< only over the last cone step that moved
};

struct RelaxedConeTraceOptions {
    int cone_steps = 15;   ///< the chapter's default
    int binary_steps = 8;  ///< the chapter's default
    ConeLookup lookup = ConeLookup::Bilinear;
    ConeSearchRange search = ConeSearchRange::WholeRay;
};

class RelaxedConeTracer {
public:
    /// `cone_ratios`: W*H ratios (horizontal texels per texel of depth), row-major as the field's
    /// depths, baked for this field (whose depths, in texels, fix the relief depth). Both must outlive
    /// the tracer. No floor test is needed: a cone step never goes below the surface depth, which is
    /// at most the relief depth. Throws std::invalid_argument when the sizes do not match or a ratio
    /// is negative or not finite.
    RelaxedConeTracer(const HeightField& field, const std::vector<float>& cone_ratios);

    /// The ray entering the top plane at texel (x, y) with unit direction d (d.z > 0).
    /// TraceHit: x, y (texels), z (depth), t (along the ray); steps = cone steps + binary steps;
    /// fetches = cone-map reads (one per cone step; a bilinear read is one texture fetch) + depth
    /// reads (one per cone step and per binary step); converged = some read found the ray at or
    /// below the surface, so a crossing was bracketed (false: after all cone steps the ray was still
    /// above the surface as far as it read); hit = true. Does not allocate; thread-safe.
    /// Throws std::invalid_argument for d.z <= 0 or negative step counts.
    TraceHit trace(double x, double y, const Direction& d, const RelaxedConeTraceOptions& options = {}) const;

    /// The cone ratio read at texel (x, y) (texel (i + 0.5, j + 0.5) is sample (i, j); wrap or clamp
    /// as the field).
    double cone_ratio(double x, double y, ConeLookup lookup) const;

private:
    float ratio_at(long i, long j) const {
        return ratios_[std::size_t(field_.wrap_y(j)) * std::size_t(field_.width()) + std::size_t(field_.wrap_x(i))];
    }

    const HeightField& field_;
    const std::vector<float>& ratios_;
};

}  // namespace reliefdf
