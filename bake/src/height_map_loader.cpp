#include "reliefdf/bake/height_map_loader.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <system_error>

#include "reliefdf/error.h"
#include "reliefdf/exr_file_check.h"
#include "reliefdf/volume_schema.h"
#include "png_file_check.h"

namespace reliefdf {
namespace {

std::string first_line(std::string text, const char* fallback = "unknown error") {
    if (auto nl = text.find('\n'); nl != std::string::npos) text.resize(nl);
    while (!text.empty() && (text.back() == ' ' || text.back() == '\r')) text.pop_back();
    return text.empty() ? fallback : text;
}

/// Points stderr at /dev/null while alive. libpng's default error handler, which OIIO 2.4's PNG reader
/// keeps, prints "libpng error: ..." on stderr before OIIO reports the same failure through geterror();
/// the caller reports it once, as one line. Only used around OIIO calls, which run on this thread.
class QuietStderr {
public:
    QuietStderr() {
        std::fflush(stderr);
        saved_ = ::dup(STDERR_FILENO);
        const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
        if (saved_ >= 0 && null >= 0) ::dup2(null, STDERR_FILENO);
        if (null >= 0) ::close(null);
    }
    QuietStderr(const QuietStderr&) = delete;
    QuietStderr& operator=(const QuietStderr&) = delete;
    ~QuietStderr() {
        std::fflush(stderr);
        if (saved_ >= 0) {
            ::dup2(saved_, STDERR_FILENO);
            ::close(saved_);
        }
    }

private:
    int saved_ = -1;
};

std::unique_ptr<OIIO::ImageInput> open_image(const std::filesystem::path& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw Error("cannot open " + quoted(path) + ": no such file");
    if (std::filesystem::is_directory(path, ec)) throw Error("cannot read " + quoted(path) + ": is a directory");
    // Devices, FIFOs and sockets have no end a decoder can rely on (/dev/zero never ends).
    if (!std::filesystem::is_regular_file(path, ec))
        throw Error("cannot read " + quoted(path) + ": not a regular file");
    // OpenImageIO picks its reader by content too, so any file with OpenEXR's magic number is checked:
    // OpenEXR's C++ reader allocates what the headers declare before reading it (exr_file_check.h).
    if (has_exr_magic(path))
        if (auto problem = exr_file_problem(path))
            throw Error("cannot read image " + quoted(path) + ": " + one_line(*problem));
    // libpng allocates what a chunk's length declares before reading it (png_file_check.h).
    if (has_png_signature(path))
        if (auto problem = png_file_problem(path))
            throw Error("cannot read image " + quoted(path) + ": " + one_line(*problem));
    std::unique_ptr<OIIO::ImageInput> in;
    {
        QuietStderr quiet;
        // Heights are data: keep them as stored, not multiplied by an alpha channel.
        OIIO::ImageSpec config;
        config.attribute("oiio:UnassociatedAlpha", 1);
        in = OIIO::ImageInput::open(path.string(), &config);
    }
    if (!in) throw Error("cannot read image " + quoted(path) + ": " + first_line(OIIO::geterror()));
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
        throw Error("image " + quoted(path) + " is empty (" + std::to_string(spec.width) + "x" +
                    std::to_string(spec.height) + ", " + std::to_string(spec.nchannels) + " channels)");
    if (spec.depth > 1) throw Error("image " + quoted(path) + " is a volume image; a 2D height map is needed");
    return in;
}

HeightMapInfo describe(OIIO::ImageInput& in) {
    const OIIO::ImageSpec& spec = in.spec();
    return {spec.width, spec.height, spec.nchannels, in.format_name(), spec.format.c_str()};
}

std::string pixel(std::size_t index, int width) {
    return "pixel (" + std::to_string(index % std::size_t(width)) + ", " + std::to_string(index / std::size_t(width)) + ")";
}

}  // namespace

HeightMapInfo probe_height_map(const std::filesystem::path& path) { return describe(*open_image(path)); }

HeightMap load_height_map(const std::filesystem::path& path, const HeightMapOptions& options) {
    auto in = open_image(path);
    const OIIO::ImageSpec spec = in->spec();
    HeightMap map;
    map.source = describe(*in);
    if (std::size_t(spec.width) * std::size_t(spec.height) > options.max_pixels)
        throw Error("image " + quoted(path) + " has " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                    " pixels, more than the memory guard allows");
    // No format stores more than kMaxSamplesPerFileByte samples in one byte of the file (deflate
    // expands a byte to at most about 1032, 8 samples each at 1 bit per sample): a header that claims
    // more is damaged or hostile, and is refused before its pixels are allocated.
    constexpr std::uintmax_t kMaxSamplesPerFileByte = 16384;
    std::error_code size_error;
    const std::uintmax_t file_bytes = std::filesystem::file_size(path, size_error);
    const std::uintmax_t samples = std::uintmax_t(spec.width) * std::uintmax_t(spec.height) * std::uintmax_t(spec.nchannels);
    if (!size_error && samples / kMaxSamplesPerFileByte > file_bytes)
        throw Error("image " + quoted(path) + " claims " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                    " pixels of " + std::to_string(spec.nchannels) + " channel(s) in " + std::to_string(file_bytes) +
                    " bytes, more than any format compresses: the file is damaged");
    if (options.channel && (*options.channel < 0 || *options.channel >= spec.nchannels))
        throw Error("channel " + std::to_string(*options.channel) + " is out of range: " + quoted(path) + " has " +
                    std::to_string(spec.nchannels) + " channel(s) (0.." + std::to_string(spec.nchannels - 1) + ")");

    const std::size_t npix = std::size_t(spec.width) * std::size_t(spec.height);
    std::vector<float> pixels(npix * std::size_t(spec.nchannels));
    // OIIO converts integer formats to [0,1] floats; no colour transform is applied (heights are data).
    // Some readers (JPEG, TIFF) record an error for a truncated file yet return true, filling the
    // missing pixels with grey or zeros: a recorded error fails the read too.
    bool read_ok = false;
    {
        QuietStderr quiet;
        read_ok = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data()) && !in->has_error();
    }
    if (!read_ok)
        throw Error("cannot read pixels of " + quoted(path) + ": " +
                    first_line(in->geterror(), "the file is truncated or corrupt"));
    in->close();

    std::vector<float> heights(npix);
    const int nc = spec.nchannels;
    const bool luminance = reads_luminance(map.source, options);
    const int channel = options.channel.value_or(0);
    for (std::size_t p = 0; p < npix; ++p) {
        const float* px = &pixels[p * nc];
        // Every sample read must be a height in [0, 1] itself: an RGB pixel (2, -0.5, 0.5) has an
        // in-range luminance but is no height map.
        for (int c = luminance ? 0 : channel; c < (luminance ? 3 : channel + 1); ++c) {
            if (!std::isfinite(px[c]))
                throw Error("image " + quoted(path) + " has a non-finite sample at " + pixel(p, spec.width));
            if (px[c] < 0.0f || px[c] > 1.0f)
                throw Error("image " + quoted(path) + " has sample " + std::to_string(px[c]) + " at " + pixel(p, spec.width) +
                            " outside [0, 1]; normalise the height map first");
        }
        // The luminance weights sum to 1 only up to float rounding: white may come out a hair above.
        const float h = luminance ? 0.2126f * px[0] + 0.7152f * px[1] + 0.0722f * px[2] : px[channel];
        heights[p] = std::clamp(h, 0.0f, 1.0f);
    }

    map.width = spec.width;
    map.height = spec.height;
    if (options.resize && (options.resize->first != spec.width || options.resize->second != spec.height)) {
        const auto [w, h] = *options.resize;
        OIIO::ImageBuf src(OIIO::ImageSpec(spec.width, spec.height, 1, OIIO::TypeDesc::FLOAT), heights.data());
        OIIO::ImageBuf dst;
        if (!OIIO::ImageBufAlgo::resize(dst, src, "", 0.0f, OIIO::ROI(0, w, 0, h, 0, 1, 0, 1)))
            throw Error("cannot resize " + quoted(path) + ": " + first_line(dst.geterror()));
        heights.assign(std::size_t(w) * std::size_t(h), 0.0f);
        dst.get_pixels(OIIO::ROI(0, w, 0, h, 0, 1, 0, 1), OIIO::TypeDesc::FLOAT, heights.data());
        for (float& v : heights) v = std::clamp(v, 0.0f, 1.0f);  // filter ringing
        map.width = w;
        map.height = h;
    }
    map.heights = std::move(heights);
    return map;
}

Parameters source_parameters(const HeightMapInfo& source, const HeightMapOptions& options, bool invert) {
    const bool luminance = reads_luminance(source, options);
    return {{kBakeInvert, std::int64_t(invert)},
            {kBakeChannel, luminance ? ParameterValue(kBakeChannelLuminance) : ParameterValue(std::int64_t(options.channel.value_or(0)))},
            {kBakeSourceWidth, std::int64_t(source.width)},
            {kBakeSourceHeight, std::int64_t(source.height)}};
}

std::vector<float> heights_to_depths(const std::vector<float>& heights, double depth_texels, bool invert) {
    std::vector<float> depth(heights.size());
    for (std::size_t p = 0; p < heights.size(); ++p)
        depth[p] = float(depth_texels * (invert ? double(heights[p]) : 1.0 - double(heights[p])));
    return depth;
}

}  // namespace reliefdf
