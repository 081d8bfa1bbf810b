#pragma once
/// @file refined_distance.h
/// @brief The refined, cone-constrained distance map of O. N. Romanyuk, O. O. Dudnyk, "Development
/// of texturing methods for photorealistic rendering", Vinnytsia National Technical University,
/// 2017, and its directional variant: per voxel, a lower bound of the shortest free path that a ray
/// which can actually reach the voxel from the top plane can still travel, safe under trilinear
/// lookups or, baked for them, nearest-voxel lookups. The derivation is in docs/algorithms.md, "The refined map and the directional cone maps".
///
/// Definition (docs/algorithms.md, "Definition"). For a point P above the relief, A(P) is the set of
/// unit directions d with polar angle <= max_angle whose segment from the top plane down to P misses
/// the solid; r(P) = inf over d in A(P) of the free length from P along d. For a cone bin B, r_B(P)
/// takes the inf over A(P) intersected with B only.
///
/// What is stored, and why it is safe (docs/algorithms.md, "What is stored, and why trilinear
/// lookups of it are safe"). Let m = shape.half_voxel_diagonal() * (1 + 1e-6) (half a voxel
/// diagonal, sqrt(2 + dz^2) / 2, rounded up a little so float arithmetic stays on the safe side) and
/// M = 2m, the farthest a point of the cells around a voxel is from its centre. The runtime reads a
/// trilinear blend of the 8 voxels around Q; with weights w_i, sum w_i |v_i - Q| <= m (Jensen). So if
/// every voxel v satisfies g(v) <= r(Q) + |v - Q| - m for all Q in the cells around v, the blend at
/// Q is <= r(Q). For each bin B the baker stores
///     g(v) = max(donnelly(v) - m, min(min over i = 0..3 of [tau(rho_i+1) + rho_i] - m, L_B)),
///     rho_i = i M / 4,  L_B = R / cos(theta1 of B),
/// where tau(rho) is a free length proven for every ray of B that can reach the rho-ball around v
/// (+inf when none is proven to), and g(v) = donnelly(v) - m where the inner minimum is +inf (every
/// ray of B is proven blocked within M of v, so no reachable lookup of B blends v in) and where
/// donnelly(v) = 0 (v's centre is in the solid: lowering a value is always safe, and bounds there
/// could only be small positive numbers). Each part satisfies the condition:
///  - donnelly(v) - m, because the distance field is 1-Lipschitz and never exceeds r;
///  - tau(rho_i+1) + rho_i - m for the Q with |Q - v| in [rho_i, rho_i+1]: r(Q) >= tau(rho_i+1)
///    there (Q is in the rho_i+1-ball) and |v - Q| >= rho_i, and the four ranges cover [0, M];
///  - the cap L_B, the longest way to the floor inside B, only lowers values;
/// and the max of two bounds that each satisfy it satisfies it too. The refined map is the bin map
/// of the whole cone (bands = sectors = 1) or, with more bins, the minimum of the bin maps. A voxel
/// whose running minimum is already <= donnelly(v) is skipped by later patches: g(v) is
/// donnelly(v) - m whatever they would add.
///
/// Nearest-voxel lookups (Lookup::Nearest; docs/algorithms.md, "Nearest-voxel lookups"). A nearest
/// lookup at Q reads the voxel whose cell holds Q, and every point of that cell is within m of its
/// centre, so g(v) <= r(Q) for all Q with |Q - v| <= m suffices, and the baker stores
///     g(v) = max(donnelly(v) - m, min(tau(m), L_B)):
/// the same sweep with the radii {0, m} and no -m margin (donnelly(v) - m <= donnelly(Q) <= r(Q),
/// and r(Q) >= tau(m) as Q is in the m-ball). Such a voxel is settled once its running minimum is
/// <= donnelly(v) - m.
///
/// How tau is bounded (docs/algorithms.md, "How τ is bounded"). tau(rho) is a minimum over the
/// bin's sweep patches (make_sweep_directions) of a bound that holds for every direction of the
/// patch: a ray from Q (|Q - v| <= rho) whose direction is within angle a of the patch centre c
/// stays within rho + 2 sin(a/2) t of the central line v + t c (plus the offset between the line
/// and the voxel centres it is snapped to). It is free while the distance field on the central line
/// exceeds that tube radius (ball test), and while the horizontal clearance to the solid's
/// cross-section at the deepest level the tube can reach exceeds its horizontal radius
/// (cross-section test, on a Donnelly bake of the relief stretched in depth; its intervals are built
/// for the ball of radius M/2 for rho_1, rho_2 and of radius M for rho_3, rho_4, and for nearest
/// lookups for the ball of radius m, the one radius); the patch's bound
/// is the larger of the two. A patch counts as unreachable from the rho-ball only when the interior
/// distance (the Donnelly bake of the mirrored relief) proves that every such ray, traced back up,
/// runs through solid. Along each central line the tests are sweeps over the slices: a running
/// maximum (reachability, top-down) and monotone stacks of segment thresholds and of interval
/// clearances (free length, bottom-up); each voxel's first search on a stack is binary, the ones
/// for smaller radii scan down from the previous answer.
#include <functional>
#include <vector>

#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/direction_bins.h"
#include "reliefdf/runtime/volume.h"
#include "reliefdf/runtime/volume_sampler.h"

namespace reliefdf {

struct RefinedOptions {
    /// Cone of admissible directions and its bins. bands = sectors = 1 bakes the refined map alone;
    /// more bins bake one directional cone map per bin (the refined map is their minimum).
    ConeBinning binning;
    /// Sweep directions over the whole cone, at least (one sweep each, so the bake time is linear in
    /// it; docs/algorithms.md, "How τ is bounded").
    int directions = 128;
    /// The lookup the stored values are made safe for: a trilinear blend of the 8 voxels around a
    /// point, or the one voxel whose cell holds it (tighter: no support ball, no -m margin).
    Lookup lookup = Lookup::Trilinear;
    /// Called after each finished sweep direction with (done, total); may be called from any thread.
    std::function<void(int, int)> progress;
};

struct RefinedMaps {
    std::vector<float> refined;             ///< over the whole cone
    std::vector<std::vector<float>> cones;  ///< one per bin when binning.count() > 1, else empty
    int sweep_directions = 0;               ///< patches actually swept
    double max_half_angle = 0;              ///< radians, the widest patch
    double support_radius_m = 0;            ///< m, half a voxel diagonal (texels)
};

/// `donnelly`: a conservative Donnelly map of the same field and shape (bake_donnelly or the exact
/// path); the result never drops below donnelly - m. Deterministic for any thread count.
RefinedMaps bake_refined(const HeightField& field, const VolumeShape& shape, const std::vector<float>& donnelly,
                         const RefinedOptions& options = {});

}  // namespace reliefdf
