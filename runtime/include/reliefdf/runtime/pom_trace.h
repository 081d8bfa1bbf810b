#pragma once
/// @file pom_trace.h
/// @brief Baseline: parallax occlusion mapping (POM) as in the DirectX SDK sample
/// ParallaxOcclusionMapping (N. Tatarchuk, "Dynamic Parallax Occlusion Mapping with Approximate Soft
/// Shadows", I3D 2006 / "Practical Parallax Occlusion Mapping", ShaderX5): a linear search in equal
/// depth steps whose count grows as the view grazes, then a refinement between the last two
/// samples. It reads no precomputed data beyond the height samples, so it is what a distance map has
/// to beat; and it can tunnel (step over thin relief), which the tests measure.
///
/// What it does here, on the triangulated surface of height_field.h (so its hits are comparable with
/// the exact reference, `first_surface_hit` and the CGAL caster):
///  - n = round(lerp(max_samples, min_samples, cos theta)), cos theta = d.z (the sample's
///    `lerp(g_nMaxSamples, g_nMinSamples, dot(V, N))`; the SDK truncates, we round); at least 1.
///  - The ray is sampled at depths z_k = k R / n, k = 0 .. n-1, as the SDK's loop does (its first
///    sample is at the top plane; here a sample at the top that lies on the surface ends the search
///    at t = 0, the exact answer). Sample k+1 = n is the floor, which is solid by definition
///    (docs/api.md "Geometry (shared by every tool)"), so it is known to be at or below the surface without a fetch.
///  - At the first k where the ray is at or below the surface (depth z_k >= surface depth), the
///    interval between samples k-1 and k is bisected `refine_steps` times (one depth fetch each), and
///    the ray is finally intersected with the chord through the two bracketing samples (the SDK's
///    own refinement, which needs no further fetch; exact when the surface is linear there).
///  - If the first such k is the floor and no bisection sample finds the surface either, no crossing
///    was found: the hit is the floor point (t = R / d.z) and `converged` is false.
#include "reliefdf/runtime/direction_bins.h"
#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/relief_tracer.h"

namespace reliefdf {

struct PomOptions {
    int min_samples = 8;   ///< linear samples for a ray along the normal (the SDK's g_nMinSamples)
    int max_samples = 50;  ///< linear samples for a grazing ray (g_nMaxSamples)
    int refine_steps = 8;  ///< bisection steps between the last two linear samples
    /// true: intersect the ray with the chord through the final bracket's two samples (no fetch);
    /// false: return the bracket's midpoint (plain bisection).
    bool final_chord = true;
};

/// Linear sample count for a ray with cos theta = cos_theta (clamped to [0, 1]).
int pom_sample_count(double cos_theta, const PomOptions& options = {});

/// The ray entering the top plane at texel (x, y) with unit direction d (d.z > 0) through the relief
/// of depth `depth_texels` whose surface is `field` (texel (x, y) = lattice (x - 0.5, y - 0.5)).
/// TraceHit: x, y (texels), z (depth), t (along the ray); steps = linear samples + bisection steps;
/// fetches = depth samples taken (the floor is never fetched); converged = a surface crossing was
/// bracketed (false: the ray was sent to the floor); hit = true. Does not allocate; thread-safe.
/// Throws std::invalid_argument for d.z <= 0 or sample counts < 1.
TraceHit pom_trace(const HeightField& field, double depth_texels, double x, double y, const Direction& d,
                   const PomOptions& options = {});

}  // namespace reliefdf
