// `reliefdf view`: a self-contained WebGL2 page (view_page.h) that draws a baked volume with the GLSL
// tracer from a moving camera, with the camera model, shading and URL of `reliefdf render`.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "commands.h"
#include "file_identity.h"
#include "number_flag.h"
#include "reliefdf/image/color_image_loader.h"
#include "reliefdf/io/atomic_file.h"
#include "reliefdf/runtime/error.h"
#include "reliefdf/runtime/height_field.h"
#include "view_page.h"
#include "volume_input.h"

namespace reliefdf::cli {
namespace {

namespace fs = std::filesystem;

/// The page's whole size may be at most this many MiB: a browser holds the page's text and the
/// decoded textures at once, and V8's strings end near 512 MiB.
constexpr std::uint64_t kMaxPageMib = 512;

struct ViewArgs {
    std::string map, output, color;
    ViewGridFormat format = ViewGridFormat::R16F;
    std::uint64_t max_page_mib = 256;
    bool quiet = false;
    VolumeReadOptions read;
    ImageReaders color_readers = ImageReaders::Checked;
};

/// An output that is an input would replace what the page is made from.
void check_view_files(const ViewArgs& args) {
    const FileIdentity output = file_identity(args.output);
    for (const std::string& input : {args.map, args.color})
        if (!input.empty() && file_identity(input) == output)
            throw UsageError(reliefdf::quoted(args.output) + " is the input " + reliefdf::quoted(input) + ": view never overwrites its inputs");
}

int run_view(const ViewArgs& args) {
    const auto start = std::chrono::steady_clock::now();
    if (fs::path(args.output).extension() != ".html") throw UsageError("-o must name a .html file");
    check_output_location(args.output);
    check_view_files(args);

    const Volume volume = read_volume_with_surface(args.map, args.read, "view");
    const HeightField field(volume.shape.width, volume.shape.height, volume.surface_depth, volume.wrap);
    const ReliefTracer tracer = tracer_for(volume, field, args.map);
    std::optional<MipPyramid> pyramid;
    ViewPageLimits limits;
    limits.max_bytes = args.max_page_mib << 20;
    // The colour image's decoding may take several times the bytes it adds to the page (its floats,
    // the resampled copies, the pyramid): 8 times the page's limit bounds it, and the page's own
    // check refuses what would not fit.
    if (!args.color.empty())
        pyramid.emplace(load_color_image(args.color, {.readers = args.color_readers, .max_bytes = limits.max_bytes * 8}), volume.wrap);
    const ViewPageContent content{.volume = volume,
                                  .tracer = tracer,
                                  .colour = pyramid ? &*pyramid : nullptr,
                                  .format = args.format,
                                  .title = fs::path(args.map).filename().string()};
    std::string page;
    try {
        page = make_view_page(content, limits);
    } catch (const Error& e) {
        throw Error("cannot make a page of " + reliefdf::quoted(args.map) + ": " + e.what());
    }
    write_file_atomically(args.output, [&](std::ofstream& out) { out.write(page.data(), std::streamsize(page.size())); });
    if (!args.quiet) {
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::cerr << "wrote " << args.output << ": " << page.size() << " bytes (" << volume.shape.width << "x" << volume.shape.height
                  << "x" << volume.shape.slices << ", grids " << to_string(args.format)
                  << (pyramid ? ", colour " + std::to_string(pyramid->level(0).width()) + "x" + std::to_string(pyramid->level(0).height())
                              : std::string())
                  << ") (" << seconds << " s)\n";
    }
    return 0;
}

}  // namespace

std::function<int()> add_view_command(CLI::App& app) {
    auto args = std::make_shared<ViewArgs>();
    CLI::App* cmd = app.add_subcommand("view", "Write a self-contained WebGL2 page that draws the map with the GLSL tracer");
    cmd->set_version_flag("--version", "reliefdf " RELIEFDF_VERSION);
    cmd->add_option("map", args->map, "A .vdb or .exr volume written by reliefdf bake (format 2)")->required();
    cmd->add_option("-o,--output", args->output, "The page, a .html file (written atomically)")->required();
    add_unverified_flag(cmd, args->read, &args->color_readers);
    cmd->add_option("--color", args->color,
                    "Colour texture, one copy per tile (" + checked_image_formats() +
                        ", or with --unverified any format OpenImageIO reads; resampled to powers of two); "
                        "default: white, shading only");
    cmd->add_option_function<std::string>(
           "--grid-format", [args](const std::string& text) { args->format = *parse_view_grid_format(text); },
           "How the page stores the grids: r16f (16-bit floats rounded down, half the size) or r32f (the file's floats)")
        ->check(CLI::Validator([](const std::string& text) { return parse_view_grid_format(text) ? std::string() : "expected r16f or r32f"; },
                               "r16f or r32f"))
        ->default_str("r16f");
    add_number(cmd, "--max-page-mib", args->max_page_mib, std::uint64_t(1), kMaxPageMib,
               "Refuse a page larger than this many MiB (the textures in base64, 4/3 of their bytes)")
        ->capture_default_str();
    cmd->add_flag("-q,--quiet", args->quiet, "No closing line");
    return [args] { return run_view(*args); };
}

}  // namespace reliefdf::cli
