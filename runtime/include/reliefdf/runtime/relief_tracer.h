#pragma once
/// @file relief_tracer.h
/// @brief Parallax lookup with a baked volume: sphere-trace a view ray through the Donnelly map
/// (W. Donnelly, GPU Gems 2, ch. 8), the refined map or the directional cone map of the ray's bin
/// (Romanyuk & Dudnyk 2017; docs/algorithms.md "The refined map and the directional cone maps"), then finish exactly against the height samples
/// (surface_hit.h), so the hit is the true first intersection and the ray never tunnels. Also the
/// reverse query the visibility-aware filters need: does relief hide a surface point from a viewer.
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "reliefdf/runtime/direction_bins.h"
#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/height_pyramid.h"
#include "reliefdf/runtime/option_range.h"
#include "reliefdf/runtime/volume.h"
#include "reliefdf/runtime/volume_sampler.h"

namespace reliefdf {
namespace detail {
struct LaneRay;
struct LaneOptions;
}  // namespace detail

/// Which grid steps the ray. Cones picks the bin of the ray's direction; rays outside the baked
/// cone (and files without the grid asked for) fall back to the Donnelly map (stepped with −m; or,
/// in a volume without it, donnelly_unsafe). DonnellyUnsafe and RefinedUnsafe step the unsafe variants
/// as stored (volume_schema.h): they can pass the first hit, and the exact finish then finds a
/// later one.
enum class TraceVariant { Donnelly,
                          Refined,
                          Cones,
                          DonnellyUnsafe,
                          RefinedUnsafe };
/// "donnelly", "refined", "cones", and the unsafe ones by their grid names (also as earlier files
/// spelled them, canonical_grid_name() of volume_schema.h).
std::optional<TraceVariant> parse_trace_variant(std::string_view text);
std::string_view to_string(TraceVariant variant);
/// True for the variants that step an unsafe grid (DonnellyUnsafe, RefinedUnsafe): they can step past a hit.
bool is_unsafe(TraceVariant variant);

enum class TraceMode {
    Converge,    ///< sphere-trace to `epsilon` (at most max_steps), then intersect exactly
    FixedSteps,  ///< exactly `fixed_steps` steps and no final intersection (Donnelly's shader: 16)
};

/// How the exact finish walks the height samples.
enum class ExactWalk { Cells,
                       Pyramid };
std::optional<ExactWalk> parse_exact_walk(std::string_view text);  ///< "cells", "pyramid"
std::string_view to_string(ExactWalk walk);

/// TraceOptions::max_travel_depths and the bound of visible(): 1024 relief depths of horizontal travel.
inline constexpr double kDefaultMaxTravelDepths = 1024;

struct TraceOptions {
    TraceVariant variant = TraceVariant::Refined;
    TraceMode mode = TraceMode::Converge;
    double epsilon = 0.05;  ///< stop distance of the sphere tracing, texels
    /// Converge mode: hand off to the exact cell walk as soon as a sphere step would advance less
    /// than `handoff_cells` walk cells do, i.e. once the sampled value is at most
    /// handoff_cells / (|d.x| + |d.y|) (a ray crosses |d.x| + |d.y| lattice cells per texel it
    /// travels; a step and a cell cost one fetch each), or at most epsilon. 0: epsilon alone.
    /// Stopping earlier never lets a ray tunnel, since the walk is exact from wherever it starts.
    /// 1, the break-even, takes the fewest fetches on the sample maps (docs/algorithms.md).
    double handoff_cells = 1;
    /// Converge mode: the exact finish walks every cell the ray crosses (Cells), or skips the blocks
    /// of cells it crosses above their highest sample (Pyramid, height_pyramid.h); the same hits.
    /// After the hand-off a view ray is close to the surface and walks a few cells, where block tests
    /// only add fetches (docs/algorithms.md), so Cells is the default; visible() always uses the
    /// pyramid, since its walks up to the top plane are long.
    ExactWalk walk = ExactWalk::Cells;
    int max_steps = 64;
    int fixed_steps = 16;
    /// @brief Converge mode: how far the exact walk searches, as horizontal travel in relief depths R
    /// (VolumeShape::depth_texels), from the entry point on. A ray that has travelled
    /// max_travel_depths · R texels sideways without meeting the surface gives up: hit = false,
    /// bound = true (docs/algorithms.md "The bound on a trace's work").
    /// @param max_travel_depths > 0; +inf removes the bound, and then the walk of a grazing ray costs
    /// time in proportion to 1 / d.z (about R / d.z cells before it reaches the floor).
    /// @note A ray reaches the floor within R · tan θ of horizontal travel (θ its polar angle), so rays
    /// at least atan(1 / max_travel_depths) below the horizontal (0.056° for the default) are never cut
    /// short: they hit or reach the floor first. The walk visits at most √2 · max_travel_depths · R + 3
    /// cells (|d.x| + |d.y| is at most √2 times the horizontal component), plus, with
    /// ExactWalk::Pyramid, up to one block test per pyramid level per cell. On the sample maps every
    /// view ray of 512² renders with the camera 10°–20° above the tile hits within 567 R, and random
    /// rays 0.1° below the horizontal within 516 R: the default 1024 keeps all of them
    /// (docs/benchmarks.md "Travel of grazing rays").
    double max_travel_depths = kDefaultMaxTravelDepths;
};

/// The ranges the options take from the CLI (`compare --epsilon`, `--handoff`, `--steps`,
/// `--max-travel`) and from the Python package's Tracer.trace. The travel bound's range is finite, so
/// every call through them ends.
inline constexpr OptionRange<double> kEpsilonRange{1e-6, 100.0};
inline constexpr OptionRange<double> kHandoffRange{0.0, 1e6};
inline constexpr OptionRange<int> kMaxStepsRange{1, 1 << 20};
inline constexpr OptionRange<int> kFixedStepsRange{1, 4096};
inline constexpr OptionRange<double> kMaxTravelDepthsRange{1e-3, 1e9};

/// The sampled value at or below which a converge-mode trace along `d` hands off to the exact walk.
double handoff_value(const Direction& d, const TraceOptions& options);

/// The distance along `d` at which a ray has travelled max_travel_depths · depth_texels horizontally:
/// where a converge-mode trace (TraceOptions::max_travel_depths) and visible() give up. +inf for a
/// vertical ray; 0 for a bound that is not positive (NaN included).
double travel_bound(const Direction& d, double depth_texels, double max_travel_depths);

struct TraceHit {
    double x = 0, y = 0, z = 0;  ///< texel space (x, y as the volume's; z = depth)
    double t = 0;                ///< distance from the entry point along the ray
    double stop_t = 0;           ///< where the stepping stopped, before the exact finish
    int steps = 0;               ///< sphere-tracing steps, one volume fetch each
    int fetches = 0;             ///< volume fetches (= steps) + cells of the exact finish (one 4-sample gather each)
    bool converged = false;      ///< true: (x, y, z) is the exact first hit
    /// false: no hit. Either the ray is no view ray (bound = false; see trace()), or the exact walk
    /// gave up at TraceOptions::max_travel_depths (bound = true).
    bool hit = true;
    /// Converge mode: the walk found no hit within the travel bound (travel_bound()) and gave up;
    /// (x, y, z) and t are where it stopped searching (the bound, or the stop point of a stepping that
    /// went beyond it). Then hit = false, converged = false; steps and fetches count the work done.
    bool bound = false;
};

/// What visible() found along the way up (visibility()).
enum class Visibility {
    Visible,  ///< the walk reached the top plane: nothing hides the point
    Hidden,   ///< the relief blocks the way
    Bound,    ///< the walk gave up at the travel bound before reaching the top plane
    Refused,  ///< no query: non-finite input, a point beyond 2^40 texels, a component outside [-1, 1]
};

class ReliefTracer {
public:
    /// `surface`: the height field the volume was baked from (same size and wrap). Both must
    /// outlive the tracer. Throws std::invalid_argument on a mismatch, an empty shape, a grid of the
    /// wrong size, a grid value that is not finite and within 1e6 texels, a refined grid without
    /// the cone parameters it is stepped by (kParamMaxAngleDeg, kParamConeBands, kParamConeSectors
    /// of volume_schema.h) or with out-of-range ones, a refined or cone grid whose kParamLookup is
    /// neither kLookupTrilinear nor kLookupNearest or differs between them, and an incomplete or
    /// surplus set of cone grids.
    /// No other default is guessed: a grid without kParamLookup is read trilinearly, one with
    /// kLookupNearest by nearest-voxel lookups. Thread-safe; trace() and visible() do not allocate.
    ReliefTracer(const Volume& volume, const HeightField& surface);

    /// The ray entering the top plane at texel (x, y) with downward unit direction d (d.z > 0: z points
    /// down). Non-finite input, entries beyond 2^40 texels, components outside [-1, 1] and rays that
    /// do not go down (d.z <= 0: level, or at or above the horizontal) are no view rays: they return at
    /// once with hit = false, bound = false, t = 0 and (x, y) the entry. Every other ray ends within
    /// max_steps sphere steps (fixed_steps in FixedSteps mode) and, in converge mode, an exact walk
    /// bounded by max_travel_depths (TraceOptions): a hit, or hit = false with bound = true.
    TraceHit trace(double x, double y, const Direction& d, const TraceOptions& options = {}) const;
    /// Traces many rays, entries[i] = (x, y) along directions[i], into results[i] (all three the
    /// same size). Same results as trace() ray by ray, faster: rays are stepped interleaved so that
    /// their volume fetches overlap. Does not allocate; call it from several threads on disjoint
    /// ranges to use more cores.
    void trace_batch(std::span<const std::pair<double, double>> entries, std::span<const Direction> directions,
                     const TraceOptions& options, std::span<TraceHit> results) const;

    /// The stepping of one ray, recorded: t_after[k - 1] is where a FixedSteps trace with
    /// fixed_steps = k stops, for k = 1..t_after.size(), at the cost of one trace (convergence
    /// curves, as `reliefdf compare` plots them). It steps and never walks: at most t_after.size()
    /// fetches, whatever the direction; no view rays (as trace() refuses them) stay at t = 0.
    void trajectory(double x, double y, const Direction& d, TraceVariant variant, std::span<double> t_after) const;

    /// Whether the surface point (texel x, y; depth z) sees the top plane along the upward unit
    /// direction `toward_viewer` (z component < 0) without the relief in between: visibility() ==
    /// Visibility::Visible. So a walk that gives up at the travel bound answers false (not proven
    /// visible). Level and downward directions (z component >= 0) answer true at once, as there is no
    /// way up to be blocked on; non-finite input, points beyond 2^40 texels and direction components
    /// outside [-1, 1] answer false at once.
    /// The walk up to the top plane is long, so it skips blocks by the pyramid unless asked not to
    /// (the result is the same).
    bool visible(double x, double y, double z, const Direction& toward_viewer, ExactWalk walk = ExactWalk::Pyramid,
                 double max_travel_depths = kDefaultMaxTravelDepths) const {
        return visibility(x, y, z, toward_viewer, walk, max_travel_depths) == Visibility::Visible;
    }
    /// The same query, telling a blocked way (Hidden) from one the walk gave up on (Bound): the walk
    /// up ends once the ray has travelled max_travel_depths · R horizontally (as a trace's,
    /// TraceOptions::max_travel_depths), so points within that reach of the top plane along the
    /// direction, i.e. every point when the direction is at least atan(1 / max_travel_depths) above
    /// the horizontal, are answered Visible or Hidden. Level and downward directions are Visible.
    Visibility visibility(double x, double y, double z, const Direction& toward_viewer, ExactWalk walk = ExactWalk::Pyramid,
                          double max_travel_depths = kDefaultMaxTravelDepths) const;

    const ConeBinning* binning() const { return cones_.empty() ? nullptr : &binning_; }
    /// The refined grid's cone of admissible view rays and its bins (1 x 1 without cone grids);
    /// nullopt without a refined grid. A port of the tracer (the GLSL one) picks grids from it as
    /// trace() does.
    std::optional<ConeBinning> refined_binning() const { return refined_ ? std::optional<ConeBinning>(binning_) : std::nullopt; }
    /// How the refined and cone grids are read (their kParamLookup); the Donnelly grid is always read
    /// trilinearly, minus m.
    Lookup refined_lookup() const { return lookup_; }

private:
    detail::LaneRay start(double x, double y, const Direction& d, const TraceOptions& options) const;
    TraceHit finish(const detail::LaneRay& ray, const TraceOptions& options) const;
    detail::LaneOptions lane_options(const TraceOptions& options) const;
    const VolumeSampler* grid_for(const Direction& d, TraceVariant variant, double& offset) const;

    const Volume& volume_;
    const HeightField& surface_;
    HeightPyramid pyramid_;  ///< of surface_, for ExactWalk::Pyramid and visible()
    std::optional<VolumeSampler> donnelly_, refined_, donnelly_unsafe_, refined_unsafe_;
    std::vector<VolumeSampler> cones_;
    ConeBinning binning_;
    Lookup lookup_ = Lookup::Trilinear;  ///< of the refined and cone grids
    double cos_max_angle_ = 0;           ///< rays with d.z below it are outside the baked cone
    double cos_max_angle_unsafe_ = 0;    ///< the same for refined_unsafe
    double m_ = 0;                       ///< half the voxel diagonal: what makes the Donnelly map safe under trilinear lookups
};

}  // namespace reliefdf
