#pragma once
/// @file relaxed_cone_map.h
/// @brief Baseline: the relaxed cone map of F. Policarpo & M. M. Oliveira, "Relaxed Cone Stepping for
/// Relief Mapping", GPU Gems 3, ch. 18 (2007), baked exactly for the triangulated surface of
/// height_field.h. The runtime tracer is relaxed_cone_trace.h.
///
/// What a relaxed cone is. Cone step mapping (J. Dummer, "Cone Step Mapping", 2006) stores per texel
/// the widest upward-opening cone, apex at the texel's surface point, that holds no relief: a ray
/// stepping to the cone's boundary can never pass through the surface, but stops short of it. The
/// relaxed cone drops the emptiness: the cone may contain relief, as long as a viewing ray that
/// enters it from above crosses the surface at most once inside it. A stepper that walks to the
/// boundary of the relaxed cone of the texel it is over therefore ends either still above the
/// surface or below it with exactly one crossing behind it in its last step, which a binary search
/// then finds.
///
/// Which rays, precisely. The chapter's generator (its depth-to-relaxed-cone shader, as reproduced in
/// public ports) shoots, from the source texel's point on the top plane (depth 0), a ray through the
/// surface point of every other texel, follows it through the solid until it leaves it, and shrinks
/// the cone so that this exit point is not inside it. The rays constrained are thus the viewing rays
/// through the top of the cone's axis — the ray of a first cone step. Stated exactly (what is baked
/// here): for the texel p with surface depth D = depth(p) > 0, and the cone
///     C_c = { (q, z) : z < D and |q - p| < c (D - z) }   (q horizontal in texels, z depth),
/// the stored ratio is
///     c(p) = sup { c : no ray from (p, 0) leaves the solid at a point of C_c }
///          = inf over exit points E = (q, s) of rays from (p, 0) with s < D of |q - p| / (D - s),
/// capped at `max_ratio`. A ray from (p, 0) starts in C_c (C_c is convex), so an exit point inside
/// C_c means an entry before it, also inside: two crossings. Without one, a ray from (p, 0) crosses at
/// most once inside C_c. (The chapter's search, 128 samples per ray and only rays through texel
/// centres, stops at or just past one of these exit points, and the ratio only grows along a ray
/// from (p, 0), so its cones are never narrower than these.)
///
/// How it is computed exactly. On a triangle T with depth plane s_T, a ray from (p, 0) through a point
/// of T leaves the solid there exactly when the plane passes above (p, 0), i.e. s_T(p) < 0 (the
/// origin is then on the solid side of the plane): either every point of T is an exit point of some
/// ray from (p, 0), or none is. The ratio |q - p| / (D - s_T(q)) grows strictly along rays from p, so
/// its minimum over T is on T's edges, where it has one stationary point in closed form. A quadtree
/// over the tiled (or border-extended) cells, holding each node's shallowest depth and steepest
/// slope, prunes nodes that cannot hold an exit triangle (s_min - slope_max * r_max >= 0) or a
/// smaller ratio (r_min / (D - s_min) >= best); nodes are visited nearest first.
///
/// Caveats, as in the chapter: (1) later cone steps start on another texel's axis below the top
/// plane, and between texel centres, neither of which this definition covers, so relaxed cone
/// stepping can still step over relief; the tests measure how often. (R. Bán, G. Valasek, C. Bálint
/// & V. A. Vad, "Robust Cone Step Mapping", EGSR 2024, discuss such failures of cone maps under
/// interpolation and errors of the chapter's generator.) (2) Texels at the top plane (D = 0) have an
/// empty cone and store the cap, as the chapter's generator stores its maximum for them. (3) Ratios
/// are horizontal texels per texel of depth for this field's depth R. The chapter's 8-bit maps hold
/// ratios in [0, 1] for a relief one texture width deep, which at the default R = max(W, H) / 16 is
/// a cap of 16 (`max_ratio`).
#include <vector>

#include "reliefdf/runtime/height_field.h"

namespace reliefdf {

struct RelaxedConeBakeOptions {
    /// Upper bound of the stored ratios (texels per texel of depth): texels at the top plane and
    /// texels without any exit point within reach get this value. A cone step of ratio c moves a ray
    /// of slope tan(theta) a fraction c / (c + tan(theta)) of the way down to the local surface depth, so
    /// wider cones gain little. The bake searches exit points up to max_ratio * (max depth - min depth)
    /// texels away, so its cost grows with it.
    double max_ratio = 16.0;
};

/// The relaxed cone ratio of every texel, row-major (j-major, i fastest), W*H values, rounded down to
/// float. Multithreaded (TBB) and deterministic for any thread count.
std::vector<float> bake_relaxed_cone_map(const HeightField& field, const RelaxedConeBakeOptions& options = {});

}  // namespace reliefdf
