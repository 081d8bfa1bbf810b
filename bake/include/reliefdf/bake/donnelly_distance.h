#pragma once
/// @file donnelly_distance.h
/// @brief Donnelly's distance map (W. Donnelly, "Per-Pixel Displacement Mapping with Distance
/// Functions", GPU Gems 2, ch. 8, 2005): every voxel stores the Euclidean distance, in texels, from
/// its centre to the relief solid (0 inside), baked in linear time and conservatively.
///
/// The exact distance from P = (p, z) to the solid of a height field with depth d(x) is
///     E(P)^2 = min over x of |p - x|^2 + max(0, d(x) - z)^2,
/// a continuous minimisation over the triangulated surface. For P above a sample c, and a lattice cell
/// Q with corner c nearest to P, every q in Q has |p - q|^2 >= |p - c|^2 + |c - q|^2 (P lies in the
/// quadrant opposite Q seen from c). Hence
///     E(P)^2 >= min over samples c of |p - c|^2 + F(c, z),
/// with F(c, z) a lower bound of the distance from (c, z) to the solid over the four cells at c
/// (the larger of a shallowest-corner bound and half-space bounds of the cells' triangles). That is
/// a distance transform of a sampled function, which Felzenszwalb & Huttenlocher ("Distance
/// Transforms of Sampled Functions", Theory of Computing 8, 2012) compute exactly and separably with
/// lower envelopes of parabolas, in linear time per slice. Within two texels of the surface the
/// bound is then replaced by the exact distance to the 4x4 cells around P (exact there; see
/// docs/algorithms.md, "The exact 2-texel band", for the underestimate beyond, and
/// docs/benchmarks.md, "Bake accuracy", for its measured size).

#include <functional>
#include <vector>

#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/volume.h"

namespace reliefdf {

struct DonnellyOptions {
    /// Sites per texel of the lattice bound along x and y. The bound beyond the exact band is off by
    /// up to about 1/s texel next to steep surfaces; the bake costs roughly (s+1)^2/4 times as much.
    int lateral_subdivision = 3;
    /// Bake every other slice from the lattice bound and bound the ones between from their
    /// neighbours (see bake_donnelly), when slices are at most this thick (texels); 0 turns it off.
    /// 1.2-1.8 times faster; adds ~(1 - s²) Δz²/(2 E) to the underestimate where E changes with
    /// slope s in z, and up to about 0.7 Δz where the nearest surface point jumps between slices.
    double interpolate_slices_up_to = 1.0;
    /// Called after each finished slice with (slices done, total); may be called from any thread.
    std::function<void(int, int)> progress;
};

/// Whether bake_donnelly bounds any slice from its neighbours instead of baking it: slices at most
/// options.interpolate_slices_up_to thick, and at least three of them.
inline bool interpolates_slices(const VolumeShape& shape, const DonnellyOptions& options) {
    return shape.slice_thickness() <= options.interpolate_slices_up_to && shape.slices >= 3;
}

/// Slices between two baked ones (Δz from each) use that E^2 - |P|^2 is concave in P (E^2 is an
/// infimum of |P - s|^2 over the solid's points s, i.e. |P|^2 plus an infimum of affine functions),
/// so E(P)^2 >= (E(P-)^2 + E(P+)^2)/2 - Δz^2, together with E(P) >= E(P+) (the solid lies below:
/// deeper is nearer) and E(P) >= E(P-) - Δz (Lipschitz); the exact band is then applied as for any
/// slice.
///
/// Dense W x H x D distances (x fastest), conservative: never above the exact distance to the
/// triangulated surface. Runs on the calling TBB arena (limit threads with tbb::global_control);
/// the result is identical for any thread count.
std::vector<float> bake_donnelly(const HeightField& field, const VolumeShape& shape, const DonnellyOptions& options = {});

}  // namespace reliefdf
