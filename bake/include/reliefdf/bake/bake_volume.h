#pragma once
/// @file bake_volume.h
/// @brief Height field → complete distance volume: every grid a bake asks for, with its name and
/// parameters (volume_schema.h), and the surface samples. The one entry point of the baker: the
/// CLI, the tests and the benchmarks call it, so a volume is assembled in exactly one way.
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "reliefdf/bake/donnelly_distance.h"
#include "reliefdf/bake/horizon_bake.h"
#include "reliefdf/bake/refined_distance.h"
#include "reliefdf/runtime/angles.h"
#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/volume.h"

namespace reliefdf {

/// Which safe grids a bake writes. The refined map is bounded from a Donnelly map, so that is baked
/// in every case; Refined leaves it out of the volume. None writes only the unsafe variants asked for.
enum class BakeVariant { Donnelly,
                         Refined,
                         Both,
                         None };
std::optional<BakeVariant> parse_bake_variant(std::string_view text);  ///< "donnelly", "refined", "both"
std::string_view to_string(BakeVariant variant);                       ///< the same, and "none"

/// The unsafe variants (volume_schema.h, docs/algorithms.md "The unsafe variants"): the paper's
/// storage, baked beside (or instead of) the safe grids to measure what it gains and costs.
struct UnsafeVariants {
    bool donnelly_unsafe = false;  ///< grid donnelly_unsafe: the Donnelly distances, stepped without −m
    bool refined_unsafe = false;   ///< grid refined_unsafe: r(P) at the voxel centres (refined_unsafe.h)
    bool any() const { return donnelly_unsafe || refined_unsafe; }
    bool operator==(const UnsafeVariants&) const = default;
};

/// Every grid a bake is asked for, as `bake --variant` names them.
struct BakeVariants {
    BakeVariant safe = BakeVariant::Donnelly;
    UnsafeVariants unsafe;
};
/// A comma-separated list of donnelly, refined, both, donnelly_unsafe and refined_unsafe (each at most
/// once, both not with donnelly or refined; the unsafe ones also as earlier files spelled them,
/// canonical_grid_name() of volume_schema.h), or nullopt.
std::optional<BakeVariants> parse_bake_variants(std::string_view list);
std::string to_string(const BakeVariants& variants);  ///< the canonical list ("both,refined_unsafe")

/// How the Donnelly grid is computed.
enum class DonnellyMethod {
    LowerEnvelope,  ///< the fast conservative bound (donnelly_distance.h)
    ExactCgal,      ///< exact distances by a CGAL AABB tree, voxel by voxel (slow; for verification)
};

/// The stage a progress report belongs to.
enum class BakeStage { Donnelly,
                       Refined,
                       Horizon };
std::string_view to_string(BakeStage stage);  ///< "donnelly", "refined", "horizon"

struct BakeOptions {
    int slices = 16;  ///< D
    /// R: the relief depth the field's depths were scaled with (heights_to_depths); they must lie
    /// in [0, R]. No default: it belongs to the field.
    double depth_texels = 0;
    BakeVariant variant = BakeVariant::Donnelly;
    UnsafeVariants unsafe;  ///< unsafe grids to add (refined_unsafe uses max_angle_deg)
    DonnellyMethod donnelly_method = DonnellyMethod::LowerEnvelope;
    int lateral_subdivision = DonnellyOptions{}.lateral_subdivision;               ///< LowerEnvelope only
    double interpolate_slices_up_to = DonnellyOptions{}.interpolate_slices_up_to;  ///< LowerEnvelope only
    double max_angle_deg = degrees(ConeBinning{}.max_angle);                       ///< θmax of the refined and cone maps, degrees in (0, 90)
    int directions = RefinedOptions{}.directions;
    /// The lookup the refined and cone grids are safe for (stored as their kParamLookup); the
    /// Donnelly grid is the plain distance either way.
    Lookup lookup = RefinedOptions{}.lookup;
    /// Directional cone maps: cone_bins = bands × cone_sectors bins, 0 for none. Needs a variant
    /// with the refined map, and cone_sectors must divide cone_bins.
    int cone_bins = 0;
    int cone_sectors = 4;
    BandSpacing cone_band_spacing = BandSpacing::Equal;  ///< how the polar bands divide the cone
    /// The horizon map (horizon_bake.h) of the same samples, stored beside the grids; none if unset.
    /// Its own progress callback is ignored: `progress` reports it as BakeStage::Horizon.
    std::optional<HorizonOptions> horizon;
    /// Where the heights came from: Volume::source (a file name) and the source's bake metadata
    /// (height_map_loader.h: source_parameters), both stored as given.
    std::string source;
    Parameters source_parameters;
    /// Called with (stage, done, total) from any thread; optional.
    std::function<void(BakeStage, int, int)> progress;
};

/// How many grids bake_volume returns for `options`: donnelly, refined and the cone grids, as the
/// variant asks for them. A volume of S voxels stores S times this many values.
int grid_count(const BakeOptions& options);

/// An upper estimate of the bytes a bake of a width × height surface holds at its peak, writing
/// included: the grids bake_volume returns and the writer's copies of them (an OpenVDB tree and the
/// serialised stream), and the working set of the passes (the refined bake keeps several more floats
/// per voxel: the Donnelly map, interior and cross-section distances, accumulators).
/// A horizon map counts as its width × height × sectors values, and the writer's copies of them.
/// bench/run_memory_bench.py compares it with the measured peak.
std::uint64_t bake_peak_bytes(int width, int height, const BakeOptions& options);

/// Bakes `field` into a volume of field.width() × field.height() × options.slices voxels spanning
/// options.depth_texels, with field.wrap(). Grids, in order:
/// donnelly (for Donnelly and Both), refined and cone0 … cone<K-1> (for Refined and Both), then
/// donnelly_unsafe and refined_unsafe if options.unsafe asks for them.
/// The result carries the surface samples, the horizon map if options.horizon asks for one, options.source and the bake metadata: the source's
/// parameters and kBakeReliefdfVersion. Deterministic for any thread count. Throws
/// std::invalid_argument on inconsistent options, before any work.
Volume bake_volume(const HeightField& field, const BakeOptions& options);

}  // namespace reliefdf
