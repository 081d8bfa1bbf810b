#include "reliefdf/bake/bake_volume.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "reliefdf/runtime/angles.h"
#include "reliefdf/reference/exact_distance.h"
#include "reliefdf/bake/refined_unsafe.h"
#include "reliefdf/runtime/volume_schema.h"

namespace reliefdf {
namespace {

bool has_donnelly(BakeVariant v) { return v == BakeVariant::Donnelly || v == BakeVariant::Both; }
bool has_refined(BakeVariant v) { return v == BakeVariant::Refined || v == BakeVariant::Both; }

void check_options(const HeightField& field, const BakeOptions& o) {
    if (o.slices < 1) throw std::invalid_argument("bake_volume: slices must be at least 1");
    if (!(o.depth_texels > 0) || !std::isfinite(o.depth_texels))
        throw std::invalid_argument("bake_volume: depth_texels must be finite and positive");
    // Depths come from heights_to_depths(R), which rounds R - h R to float: allow that rounding.
    const double slack = 1e-5 * o.depth_texels;
    if (field.min_depth() < -slack || field.max_depth() > o.depth_texels + slack)
        throw std::invalid_argument("bake_volume: the field's depths do not lie in [0, depth_texels]");
    if (o.cone_bins < 0 || o.cone_sectors < 1 || o.cone_bins % o.cone_sectors != 0)
        throw std::invalid_argument("bake_volume: cone_bins must be a multiple of cone_sectors >= 1");
    if (o.variant == BakeVariant::None && !o.unsafe.any())
        throw std::invalid_argument("bake_volume: no grid asked for");
    if (o.cone_bins > 0 && !has_refined(o.variant))
        throw std::invalid_argument("bake_volume: cone maps need the refined variant");
    // The refined bakes check these too, but only after the Donnelly bake they are bounded from.
    if ((has_refined(o.variant) || o.unsafe.refined_unsafe) && !(o.max_angle_deg > 0 && o.max_angle_deg < 90))
        throw std::invalid_argument("bake_volume: max_angle_deg must be in (0, 90)");
    if (has_refined(o.variant) && o.directions < 1)
        throw std::invalid_argument("bake_volume: directions must be at least 1");
    if (o.horizon)
        if (auto problem = horizon_parameters_problem(o.horizon->sectors, radians(o.horizon->min_elevation_deg)))
            throw std::invalid_argument("bake_volume: " + *problem);
}

/// A progress callback for one stage, or none.
std::function<void(int, int)> stage_progress(const BakeOptions& o, BakeStage stage) {
    if (!o.progress) return {};
    return [&o, stage](int done, int total) { o.progress(stage, done, total); };
}

Grid bake_donnelly_grid(const HeightField& field, const VolumeShape& shape, const BakeOptions& o) {
    Grid grid;
    grid.name = kDonnellyGrid;
    if (o.donnelly_method == DonnellyMethod::ExactCgal) {
        grid.values = bake_donnelly_exact(field, shape, stage_progress(o, BakeStage::Donnelly));
        grid.parameters = {{kParamMethod, kMethodExactCgal}};
        return grid;
    }
    DonnellyOptions options;
    options.lateral_subdivision = o.lateral_subdivision;
    options.interpolate_slices_up_to = o.interpolate_slices_up_to;
    options.progress = stage_progress(o, BakeStage::Donnelly);
    grid.values = bake_donnelly(field, shape, options);
    grid.parameters = {{kParamMethod, kMethodLowerEnvelope},
                       {kParamExactBandTexels, 2.0},
                       {kParamLateralSubdivision, std::int64_t(o.lateral_subdivision)},
                       {kParamSlicesInterpolated, std::int64_t(interpolates_slices(shape, options) ? 1 : 0)}};
    return grid;
}

/// The refined grid, then one grid per cone bin, each with the parameters a reader needs to step it.
std::vector<Grid> bake_refined_grids(const HeightField& field, const VolumeShape& shape, const Grid& donnelly,
                                     const BakeOptions& o) {
    RefinedOptions options;
    options.binning.max_angle = radians(o.max_angle_deg);
    if (o.cone_bins > 0) {
        options.binning.sectors = o.cone_sectors;
        options.binning.bands = o.cone_bins / o.cone_sectors;
        options.binning.spacing = o.cone_band_spacing;
    }
    options.directions = o.directions;
    options.lookup = o.lookup;
    options.progress = stage_progress(o, BakeStage::Refined);
    RefinedMaps maps = bake_refined(field, shape, donnelly.values, options);

    Parameters common = {
        {kParamMethod, kMethodConeSweep},
        {kParamLookup, std::string(to_string(o.lookup))},
        {kParamMaxAngleDeg, o.max_angle_deg},
        {kParamDirections, std::int64_t(o.directions)},
        {kParamSweepDirections, std::int64_t(maps.sweep_directions)},
        {kParamMaxHalfAngleDeg, degrees(maps.max_half_angle)},
        {kParamSupportRadiusM, maps.support_radius_m},
        {kParamConeBands, std::int64_t(options.binning.bands)},
        {kParamConeSectors, std::int64_t(options.binning.sectors)},
        {kParamDonnellyMethod, donnelly.parameters.at(kParamMethod)},
    };
    // Written only when not the default, so equal-band files stay as they were.
    if (options.binning.spacing != BandSpacing::Equal) common[kParamConeBandSpacing] = std::string(to_string(options.binning.spacing));
    std::vector<Grid> grids;
    grids.push_back({kRefinedGrid, common, std::move(maps.refined)});
    for (std::size_t b = 0; b < maps.cones.size(); ++b) {
        const DirectionPatch bin = options.binning.bin(int(b));
        Parameters p = common;
        p[kParamConeBin] = std::int64_t(b);
        p[kParamConeBand] = std::int64_t(b / std::size_t(options.binning.sectors));
        p[kParamConeSector] = std::int64_t(b % std::size_t(options.binning.sectors));
        p[kParamThetaMinDeg] = degrees(bin.theta0);
        p[kParamThetaMaxDeg] = degrees(bin.theta1);
        p[kParamPhiMinDeg] = degrees(bin.phi0);
        p[kParamPhiMaxDeg] = degrees(bin.phi1);
        grids.push_back({cone_grid_name(int(b)), std::move(p), std::move(maps.cones[b])});
    }
    return grids;
}

/// The unsafe grids options.unsafe asks for, each marked kParamSafe = 0.
std::vector<Grid> bake_unsafe_grids(const HeightField& field, const VolumeShape& shape, const Grid& donnelly,
                                    const BakeOptions& o) {
    std::vector<Grid> grids;
    if (o.unsafe.donnelly_unsafe) {
        Parameters p = donnelly.parameters;
        p[kParamSafe] = std::int64_t(0);
        grids.push_back({kDonnellyUnsafeGrid, std::move(p), donnelly.values});
    }
    if (o.unsafe.refined_unsafe) {
        RefinedUnsafeOptions options;
        options.max_angle = radians(o.max_angle_deg);
        options.progress = stage_progress(o, BakeStage::Refined);
        Parameters p = {{kParamMethod, kMethodDirectionSearch},
                        {kParamSafe, std::int64_t(0)},
                        {kParamMaxAngleDeg, o.max_angle_deg},
                        {kParamToleranceTexels, options.tolerance},
                        {kParamDonnellyMethod, donnelly.parameters.at(kParamMethod)}};
        grids.push_back({kRefinedUnsafeGrid, std::move(p), bake_refined_unsafe(field, shape, donnelly.values, options)});
    }
    return grids;
}

}  // namespace

std::optional<BakeVariants> parse_bake_variants(std::string_view list) {
    BakeVariants out;
    bool donnelly = false, refined = false, both = false;
    auto once = [](bool& seen) { return !std::exchange(seen, true); };
    for (std::size_t start = 0;;) {
        const std::size_t comma = list.find(',', start);
        // The unsafe variants also under the names earlier files gave them.
        const std::string_view name =
            canonical_grid_name(list.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
        bool ok = false;
        if (name == "donnelly") ok = once(donnelly);
        else if (name == "refined")
            ok = once(refined);
        else if (name == "both")
            ok = once(both);
        else if (name == kDonnellyUnsafeGrid)
            ok = once(out.unsafe.donnelly_unsafe);
        else if (name == kRefinedUnsafeGrid)
            ok = once(out.unsafe.refined_unsafe);
        if (!ok) return std::nullopt;
        if (comma == std::string_view::npos) break;
        start = comma + 1;
    }
    if (both && (donnelly || refined)) return std::nullopt;
    out.safe = both || (donnelly && refined) ? BakeVariant::Both
               : donnelly                    ? BakeVariant::Donnelly
               : refined                     ? BakeVariant::Refined
                                             : BakeVariant::None;
    return out;
}

std::string to_string(const BakeVariants& v) {
    std::string out = v.safe == BakeVariant::None ? "" : std::string(to_string(v.safe));
    auto add = [&out](bool on, const std::string& name) {
        if (on) out += (out.empty() ? "" : ",") + name;
    };
    add(v.unsafe.donnelly_unsafe, kDonnellyUnsafeGrid);
    add(v.unsafe.refined_unsafe, kRefinedUnsafeGrid);
    return out;
}

std::optional<BakeVariant> parse_bake_variant(std::string_view text) {
    if (text == "donnelly") return BakeVariant::Donnelly;
    if (text == "refined") return BakeVariant::Refined;
    if (text == "both") return BakeVariant::Both;
    return std::nullopt;
}

std::string_view to_string(BakeVariant variant) {
    switch (variant) {
        case BakeVariant::Donnelly: return "donnelly";
        case BakeVariant::Refined: return "refined";
        case BakeVariant::Both: return "both";
        case BakeVariant::None: return "none";
    }
    return "?";
}

std::string_view to_string(BakeStage stage) {
    switch (stage) {
        case BakeStage::Donnelly: return "donnelly";
        case BakeStage::Refined: return "refined";
        case BakeStage::Horizon: return "horizon";
    }
    return "?";
}

int grid_count(const BakeOptions& options) {
    const int donnelly = has_donnelly(options.variant) ? 1 : 0;
    const int refined = has_refined(options.variant) ? 1 + options.cone_bins : 0;
    return donnelly + refined + int(options.unsafe.donnelly_unsafe) + int(options.unsafe.refined_unsafe);
}

std::uint64_t bake_peak_bytes(int width, int height, const BakeOptions& options) {
    // Floats per voxel, fitted to measured peaks with a margin (bench/run_memory_bench.py): each grid
    // about 2.1 (its values, the writer's OpenVDB tree and the serialised stream), plus the working set:
    // about 1.3 for the Donnelly bake alone, about 4 once the refined passes run.
    const double per_grid = 2.5;
    // refined_unsafe searches voxel by voxel and holds no working grids beyond the Donnelly map's.
    const double working = has_refined(options.variant) ? 4.5 : 1.5;
    const double voxels = double(width) * double(height) * double(std::max(options.slices, 1));
    const double horizon = options.horizon ? double(width) * double(height) * double(options.horizon->sectors) : 0;
    const double bytes = (voxels * (per_grid * grid_count(options) + working) + horizon * per_grid) * double(sizeof(float));
    return bytes >= 1.8e19 ? std::numeric_limits<std::uint64_t>::max() : static_cast<std::uint64_t>(bytes);
}

Volume bake_volume(const HeightField& field, const BakeOptions& options) {
    check_options(field, options);
    Volume volume;
    volume.shape = {field.width(), field.height(), options.slices, options.depth_texels};
    volume.wrap = field.wrap();
    volume.surface_depth = field.depths();  // for exact final hits (ReliefTracer, reliefdf compare)
    volume.source = options.source;
    volume.bake = options.source_parameters;
    if (volume.bake.contains(kBakeReliefdfVersion))
        throw std::invalid_argument("bake_volume: the source parameters may not set " + kBakeReliefdfVersion);
    volume.bake[kBakeReliefdfVersion] = std::string(RELIEFDF_VERSION);

    if (options.horizon) {
        HorizonOptions horizon = *options.horizon;
        horizon.progress = stage_progress(options, BakeStage::Horizon);
        volume.horizon = bake_horizon_map(field, horizon);
    }
    Grid donnelly = bake_donnelly_grid(field, volume.shape, options);
    std::vector<Grid> refined;
    if (has_refined(options.variant)) refined = bake_refined_grids(field, volume.shape, donnelly, options);
    std::vector<Grid> unsafe = bake_unsafe_grids(field, volume.shape, donnelly, options);
    if (has_donnelly(options.variant)) volume.grids.push_back(std::move(donnelly));
    for (Grid& g : refined) volume.grids.push_back(std::move(g));
    for (Grid& g : unsafe) volume.grids.push_back(std::move(g));
    return volume;
}

}  // namespace reliefdf
