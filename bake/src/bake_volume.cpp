#include "reliefdf/bake/bake_volume.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "reliefdf/angles.h"
#include "reliefdf/bake/exact_distance.h"
#include "reliefdf/volume_schema.h"

namespace reliefdf {
namespace {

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
    if (o.cone_bins > 0 && o.variant == BakeVariant::Donnelly)
        throw std::invalid_argument("bake_volume: cone maps need the refined variant");
    // The refined bake checks these too, but only after the Donnelly bake it is bounded from.
    if (o.variant != BakeVariant::Donnelly && !(o.max_angle_deg > 0 && o.max_angle_deg < 90))
        throw std::invalid_argument("bake_volume: max_angle_deg must be in (0, 90)");
    if (o.variant != BakeVariant::Donnelly && o.directions < 1)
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
    }
    options.directions = o.directions;
    options.lookup = o.lookup;
    options.progress = stage_progress(o, BakeStage::Refined);
    RefinedMaps maps = bake_refined(field, shape, donnelly.values, options);

    const Parameters common = {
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

}  // namespace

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
    const int donnelly = options.variant == BakeVariant::Refined ? 0 : 1;
    const int refined = options.variant == BakeVariant::Donnelly ? 0 : 1 + options.cone_bins;
    return donnelly + refined;
}

std::uint64_t bake_peak_bytes(int width, int height, const BakeOptions& options) {
    // Floats per voxel, fitted to measured peaks with a margin (bench/run_memory_bench.py): each grid
    // about 2.1 (its values, the writer's OpenVDB tree and the serialised stream), plus the working set:
    // about 1.3 for the Donnelly bake alone, about 4 once the refined passes run.
    const double per_grid = 2.5;
    const double working = options.variant == BakeVariant::Donnelly ? 1.5 : 4.5;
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
    if (options.variant == BakeVariant::Donnelly) {
        volume.grids.push_back(std::move(donnelly));
        return volume;
    }
    std::vector<Grid> refined = bake_refined_grids(field, volume.shape, donnelly, options);
    if (options.variant == BakeVariant::Both) volume.grids.push_back(std::move(donnelly));
    for (Grid& g : refined) volume.grids.push_back(std::move(g));
    return volume;
}

}  // namespace reliefdf
