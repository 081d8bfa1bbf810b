#include "bake_binding.h"

#include <nanobind/ndarray.h>
#include <nanobind/stl/filesystem.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/vector.h>
#include <nanobind/stl/string.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <optional>
#include <string>

#include "errors.h"
#include "numpy_arrays.h"
#include "reliefdf/bake/bake_file.h"
#include "reliefdf/bake/bake_volume.h"
#include "reliefdf/image/height_map_loader.h"
#include "reliefdf/runtime/direction_bins.h"
#include "reliefdf/runtime/error.h"
#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/horizon_map.h"
#include "reliefdf/io/volume_io.h"
#include "reliefdf/runtime/volume_sampler.h"
#include "reliefdf/runtime/volume_schema.h"

namespace reliefdf::python {

namespace nb = nanobind;

namespace {

/// The keywords of bake() and bake_file(): the options of `reliefdf bake`, with its defaults.
struct BakeArguments {
    int slices = 16;
    std::optional<double> depth;
    std::string variant = "donnelly";
    std::string wrap = "repeat";
    double max_angle = 80;
    int cones = 0;
    int cone_sectors = 4;
    int directions = BakeOptions{}.directions;
    int lateral_subdivision = BakeOptions{}.lateral_subdivision;
    double interpolate_slices = BakeOptions{}.interpolate_slices_up_to;
    bool invert = false;
    bool exact = false;
    std::optional<int> horizon;
    std::optional<double> horizon_min_elevation;
    int threads = 0;
    std::string cone_band_spacing = "equal";
    std::string lookup = "trilinear";
};

/// bake_file's keywords beyond bake()'s: what only a file has (channel, resize) or needs (the
/// guards, half floats, the incremental skip).
struct FileArguments {
    std::optional<int> channel;
    std::optional<std::pair<int, int>> resize;
    bool half = false;
    std::uint64_t max_voxels = FileBakeOptions{}.max_voxels;
    std::optional<std::uint64_t> max_memory;  ///< MiB, as --max-memory
    bool force = false;
    bool unverified = false;  ///< as --unverified: ImageReaders::Any
};

/// The checked options, or a ValueError naming the keyword, with the CLI's ranges. bake_file()
/// checks them again (its messages name the CLI's flags); this names Python's keywords.
FileBakeOptions file_bake_options(const BakeArguments& a) {
    FileBakeOptions file;
    BakeOptions& o = file.bake;
    check_range("slices", a.slices, 1, kMaxBakeSlices);
    o.slices = a.slices;
    if (a.depth) check_range("depth", *a.depth, 1e-6, kMaxDepthTexels);
    file.depth = a.depth;
    const std::optional<BakeVariants> variants = parse_bake_variants(a.variant);
    if (!variants)
        throw nb::value_error(("variant: '" + a.variant +
                               "' is not donnelly, refined or both and/or donnelly_unsafe, refined_unsafe, comma-separated")
                                  .c_str());
    o.variant = variants->safe;
    o.unsafe = variants->unsafe;
    const std::optional<WrapMode> wrap = parse_wrap_mode(a.wrap);
    if (!wrap) throw nb::value_error(("wrap: '" + a.wrap + "' is not repeat or clamp").c_str());
    file.wrap = *wrap;
    check_range("max_angle", a.max_angle, 1.0, 89.0);
    o.max_angle_deg = a.max_angle;
    check_range("cones", a.cones, 0, 1024);
    check_range("cone_sectors", a.cone_sectors, 1, 64);
    if (a.cones > 0 && o.variant != BakeVariant::Refined && o.variant != BakeVariant::Both) throw nb::value_error("cones needs variant 'refined' or 'both'");
    if (a.cones % a.cone_sectors != 0)
        throw nb::value_error(("cones " + std::to_string(a.cones) + " is not a multiple of cone_sectors " +
                               std::to_string(a.cone_sectors)).c_str());
    o.cone_bins = a.cones;
    o.cone_sectors = a.cone_sectors;
    const std::optional<BandSpacing> spacing = parse_band_spacing(a.cone_band_spacing);
    if (!spacing) throw nb::value_error(("cone_band_spacing: '" + a.cone_band_spacing + "' is not equal or grazing").c_str());
    o.cone_band_spacing = *spacing;
    const std::optional<Lookup> lookup = parse_lookup(a.lookup);
    if (!lookup) throw nb::value_error(("lookup: '" + a.lookup + "' is not trilinear or nearest").c_str());
    o.lookup = *lookup;
    check_range("directions", a.directions, 1, 65536);
    o.directions = a.directions;
    check_range("lateral_subdivision", a.lateral_subdivision, 1, 8);
    o.lateral_subdivision = a.lateral_subdivision;
    check_range("interpolate_slices", a.interpolate_slices, 0.0, 1e6);
    o.interpolate_slices_up_to = a.interpolate_slices;
    o.donnelly_method = a.exact ? DonnellyMethod::ExactCgal : DonnellyMethod::LowerEnvelope;
    if (a.horizon) {
        check_range("horizon", *a.horizon, kMinHorizonSectors, kMaxHorizonSectors);
        const double elevation = a.horizon_min_elevation.value_or(HorizonOptions{}.min_elevation_deg);
        check_range("horizon_min_elevation", elevation, 0.1, 89.0);
        o.horizon = HorizonOptions{.sectors = *a.horizon, .min_elevation_deg = elevation};
    } else if (a.horizon_min_elevation) {
        throw nb::value_error("horizon_min_elevation needs horizon");
    }
    file.invert = a.invert;
    check_range("threads", a.threads, 0, 1024);
    return file;
}

void add_file_arguments(FileBakeOptions& file, const FileArguments& a) {
    if (a.channel) check_range("channel", *a.channel, 0, kMaxBakeChannel);
    file.channel = a.channel;
    if (a.resize) {
        check_range("resize width", a.resize->first, 1, kMaxBakeResize);
        check_range("resize height", a.resize->second, 1, kMaxBakeResize);
    }
    file.resize = a.resize;
    file.half = a.half;
    check_range("max_voxels", a.max_voxels, std::uint64_t(1), std::uint64_t(kMaxReadableVoxels));
    file.max_voxels = a.max_voxels;
    if (a.max_memory) {
        check_range("max_memory", *a.max_memory, std::uint64_t(1), std::uint64_t(1) << 40);
        file.max_memory_bytes = *a.max_memory << 20;
    }
    file.force = a.force;
    file.readers = a.unverified ? ImageReaders::Any : ImageReaders::Checked;
}

/// The element type of a heights array (numpy's dtype name), or a ValueError.
SampleType sample_type(const std::string& dtype) {
    if (dtype == "uint8") return SampleType::UInt8;
    if (dtype == "uint16") return SampleType::UInt16;
    if (dtype == "float32") return SampleType::Float32;
    if (dtype == "float64") return SampleType::Float64;
    throw nb::value_error(("heights must be float32, float64 (in [0, 1]), uint8 or uint16, not " + dtype).c_str());
}

/// Runs `body` on at most `threads` worker threads (0: all cores), without the GIL.
template <class Body>
auto without_gil(int threads, Body&& body) {
    nb::gil_scoped_release release;
    tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
    return arena.execute(body);
}

Volume bake(nb::handle heights_object, const BakeArguments& arguments, const std::string& source) {
    const FileBakeOptions file = file_bake_options(arguments);
    BakeOptions options = file.bake;
    const nb::object array = contiguous(heights_object, nullptr, "heights");
    const std::size_t ndim = nb::cast<std::size_t>(array.attr("ndim"));
    if (ndim != 2) throw nb::value_error(("heights must be a 2D array (height, width), not " + std::to_string(ndim) + "D").c_str());
    const nb::object dtype = array.attr("dtype");
    const SampleType type = sample_type(nb::str(dtype).c_str());
    const auto heights = nb::cast<nb::ndarray<nb::numpy, nb::ndim<2>, nb::c_contig, nb::device::cpu>>(array);
    const std::size_t height = heights.shape(0), width = heights.shape(1);
    if (width == 0 || height == 0 || width > 65536 || height > 65536)
        throw nb::value_error(("heights of " + std::to_string(width) + "x" + std::to_string(height) +
                               " samples: width and height must lie in [1, 65536]").c_str());
    if (arguments.depth) check_range("depth", *arguments.depth, 1e-6, kMaxDepthTexels);
    // The CLI's default depth: a sixteenth of the larger side.
    options.depth_texels = arguments.depth.value_or(double(std::max(width, height)) / 16.0);
    options.source = source;
    options.source_parameters = {{kBakeInvert, std::int64_t(arguments.invert)},
                                 {kBakeSourceWidth, std::int64_t(width)},
                                 {kBakeSourceHeight, std::int64_t(height)}};
    const WrapMode wrap = file.wrap;
    const void* samples = heights.data();
    return without_gil(arguments.threads, [&] {
        std::vector<float> normalised;
        try {
            normalised = normalised_heights(samples, width * height, type, int(width), "heights");
        } catch (const Error& e) {
            throw nb::value_error(e.what());
        }
        const HeightField field(int(width), int(height), heights_to_depths(normalised, options.depth_texels, arguments.invert), wrap);
        return bake_volume(field, options);
    });
}

nb::dict bake_file(const std::filesystem::path& input, const std::filesystem::path& output, const BakeArguments& arguments,
                   const FileArguments& file_arguments) {
    FileBakeOptions options = file_bake_options(arguments);
    add_file_arguments(options, file_arguments);
    const FileBakeResult result = without_gil(arguments.threads, [&] { return reliefdf::bake_file(input, output, options); });
    nb::dict out;
    out["up_to_date"] = result.up_to_date;
    out["shape"] = nb::make_tuple(result.shape.slices, result.shape.height, result.shape.width);
    out["depth"] = result.shape.depth_texels;
    out["grids"] = nb::cast(result.grids);
    out["seconds"] = result.seconds;
    return out;
}

}  // namespace

void bind_bake(nb::module_& m) {
    const BakeArguments d;
    m.def(
        "bake",
        [](nb::handle heights, int slices, std::optional<double> depth, const std::string& variant, const std::string& wrap,
           double max_angle, int cones, int cone_sectors, int directions, int lateral_subdivision, double interpolate_slices,
           bool invert, bool exact, std::optional<int> horizon, std::optional<double> horizon_min_elevation, int threads,
           const std::string& cone_band_spacing, const std::string& lookup, const std::string& source) {
            return bake(heights,
                        {slices, depth, variant, wrap, max_angle, cones, cone_sectors, directions, lateral_subdivision,
                         interpolate_slices, invert, exact, horizon, horizon_min_elevation, threads, cone_band_spacing, lookup},
                        source);
        },
        nb::arg("heights"), nb::kw_only(), nb::arg("slices") = d.slices, nb::arg("depth") = nb::none(),
        nb::arg("variant") = d.variant, nb::arg("wrap") = d.wrap, nb::arg("max_angle") = d.max_angle, nb::arg("cones") = d.cones,
        nb::arg("cone_sectors") = d.cone_sectors, nb::arg("directions") = d.directions,
        nb::arg("lateral_subdivision") = d.lateral_subdivision, nb::arg("interpolate_slices") = d.interpolate_slices,
        nb::arg("invert") = d.invert, nb::arg("exact") = d.exact, nb::arg("horizon") = nb::none(),
        nb::arg("horizon_min_elevation") = nb::none(), nb::arg("threads") = d.threads,
        nb::arg("cone_band_spacing") = d.cone_band_spacing, nb::arg("lookup") = d.lookup, nb::arg("source") = "",
        "Bakes a height map into a distance volume, as `reliefdf bake` bakes an image.\n\n"
        "heights: 2D array (height, width); float32/float64 in [0, 1], or uint8/uint16 scaled to [0, 1] as an 8- or "
        "16-bit image is (v / 255, v / 65535). 1 is the top of the relief (0 with invert=True).\n"
        "slices: depth slices D. depth: relief depth R in texels (default max(width, height) / 16).\n"
        "variant: 'donnelly', 'refined' or 'both'. wrap: 'repeat' or 'clamp'.\n"
        "max_angle: the refined map's cone, degrees. cones: directional cone maps (bands x cone_sectors bins; needs "
        "'refined' or 'both'). directions, lateral_subdivision, interpolate_slices, exact, horizon, "
        "horizon_min_elevation, cone_band_spacing ('equal' or 'grazing'), lookup ('trilinear' or 'nearest'): as the "
        "CLI's flags. threads: worker threads, 0 = all cores. source: stored as the "
        "volume's source name.\n"
        "Releases the GIL. Raises ValueError for a bad argument (dtype, shape, NaN, a value outside [0, 1], an option "
        "out of range).");

    const FileArguments f;
    m.def(
        "bake_file",
        [](const std::filesystem::path& input, const std::filesystem::path& output, int slices, std::optional<double> depth,
           const std::string& variant, const std::string& wrap, double max_angle, int cones, int cone_sectors, int directions,
           int lateral_subdivision, double interpolate_slices, bool invert, bool exact, std::optional<int> horizon,
           std::optional<double> horizon_min_elevation, int threads, const std::string& cone_band_spacing,
           const std::string& lookup, std::optional<int> channel,
           std::optional<std::pair<int, int>> resize, bool half, std::uint64_t max_voxels, std::optional<std::uint64_t> max_memory,
           bool force, bool unverified) {
            return bake_file(input, output,
                             {slices, depth, variant, wrap, max_angle, cones, cone_sectors, directions, lateral_subdivision,
                              interpolate_slices, invert, exact, horizon, horizon_min_elevation, threads, cone_band_spacing,
                              lookup},
                             {channel, resize, half, max_voxels, max_memory, force, unverified});
        },
        nb::arg("input"), nb::arg("output"), nb::kw_only(), nb::arg("slices") = d.slices, nb::arg("depth") = nb::none(),
        nb::arg("variant") = d.variant, nb::arg("wrap") = d.wrap, nb::arg("max_angle") = d.max_angle, nb::arg("cones") = d.cones,
        nb::arg("cone_sectors") = d.cone_sectors, nb::arg("directions") = d.directions,
        nb::arg("lateral_subdivision") = d.lateral_subdivision, nb::arg("interpolate_slices") = d.interpolate_slices,
        nb::arg("invert") = d.invert, nb::arg("exact") = d.exact, nb::arg("horizon") = nb::none(),
        nb::arg("horizon_min_elevation") = nb::none(), nb::arg("threads") = d.threads,
        nb::arg("cone_band_spacing") = d.cone_band_spacing, nb::arg("lookup") = d.lookup, nb::arg("channel") = nb::none(),
        nb::arg("resize") = nb::none(), nb::arg("half") = f.half, nb::arg("max_voxels") = f.max_voxels,
        nb::arg("max_memory") = nb::none(), nb::arg("force") = f.force, nb::arg("unverified") = f.unverified,
        "Bakes the height map file `input` (PNG, JPEG, TIFF, OpenEXR, PNM, BMP, Radiance HDR or Targa, by its content) into `output` (.vdb or .exr), exactly as "
        "`reliefdf bake input -o output` does, with the same options and defaults (keywords are the flags' names "
        "with _ for -).\n\n"
        "channel: image channel (default: luminance of RGB, else 0). resize: (width, height) to resample to first. "
        "half: store 16-bit floats. max_voxels, max_memory (MiB, default this machine's memory): the size guards. "
        "force: bake even when the output is up to date (it records the hashes of its input and options). "
        "unverified: let OpenImageIO pick the reader among all it has (any format it reads; a damaged or hostile "
        "file can then crash a reader).\n"
        "Returns a dict: up_to_date (bool: the output was already a bake of this input and these options, and was "
        "left as it was), shape (slices, height, width), depth, grids (names), seconds.\n"
        "Releases the GIL. Raises ValueError for a bad option and reliefdf.Error for a missing, unreadable or invalid "
        "input, an unwritable output or a size guard; the output is written atomically (never partly).");
}

}  // namespace reliefdf::python
