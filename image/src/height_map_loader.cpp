#include "reliefdf/image/height_map_loader.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <system_error>

#include "reliefdf/runtime/error.h"
#include "reliefdf/runtime/volume_schema.h"
#include "image_input.h"

namespace reliefdf {
namespace {

HeightMapInfo describe(OIIO::ImageInput& in) {
    const OIIO::ImageSpec& spec = in.spec();
    return {spec.width, spec.height, spec.nchannels, in.format_name(), spec.format.c_str()};
}

std::string pixel(std::size_t index, int width) {
    return "pixel (" + std::to_string(index % std::size_t(width)) + ", " + std::to_string(index / std::size_t(width)) + ")";
}

/// Refuses a sample that is no height: NaN/Inf or outside [0, 1]. `what` names the samples ("image 'x.png'").
void check_height_sample(float value, std::size_t index, int width, const std::string& what) {
    if (!std::isfinite(value)) throw Error(what + " has a non-finite sample at " + pixel(index, width));
    if (value < 0.0f || value > 1.0f)
        throw Error(what + " has sample " + std::to_string(value) + " at " + pixel(index, width) +
                    " outside [0, 1]; normalise the height map first");
}

OIIO::TypeDesc oiio_type(SampleType type) {
    switch (type) {
        case SampleType::UInt8: return OIIO::TypeDesc::UINT8;
        case SampleType::UInt16: return OIIO::TypeDesc::UINT16;
        case SampleType::Float32: return OIIO::TypeDesc::FLOAT;
        case SampleType::Float64: return OIIO::TypeDesc::DOUBLE;
    }
    return OIIO::TypeDesc::UNKNOWN;
}

}  // namespace

HeightMapInfo probe_height_map(const std::filesystem::path& path, ImageReaders readers) {
    return describe(*open_image_checked(path, readers));
}

HeightMap load_height_map(const std::filesystem::path& path, const HeightMapOptions& options) {
    auto in = open_image_checked(path, options.readers);
    const OIIO::ImageSpec spec = in->spec();
    HeightMap map;
    map.source = describe(*in);
    check_claimed_size(path, spec, options.max_pixels);
    if (options.channel && (*options.channel < 0 || *options.channel >= spec.nchannels))
        throw Error("channel " + std::to_string(*options.channel) + " is out of range: " + quoted(path) + " has " +
                    std::to_string(spec.nchannels) + " channel(s) (0.." + std::to_string(spec.nchannels - 1) + ")");

    const std::size_t npix = std::size_t(spec.width) * std::size_t(spec.height);
    const std::vector<float> pixels = read_all_channels(path, *in);

    std::vector<float> heights(npix);
    const int nc = spec.nchannels;
    const bool luminance = reads_luminance(map.source, options);
    const int channel = options.channel.value_or(0);
    const std::string what = "image " + quoted(path);
    for (std::size_t p = 0; p < npix; ++p) {
        const float* px = &pixels[p * nc];
        // Every sample read must be a height in [0, 1] itself: an RGB pixel (2, -0.5, 0.5) has an
        // in-range luminance but is no height map.
        for (int c = luminance ? 0 : channel; c < (luminance ? 3 : channel + 1); ++c)
            check_height_sample(px[c], p, spec.width, what);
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

std::vector<float> normalised_heights(const void* samples, std::size_t count, SampleType type, int width, const std::string& what) {
    std::vector<float> heights(count);
    // The conversion read_image applies to an image's integer pixels, in pieces of int-sized counts.
    const OIIO::TypeDesc from = oiio_type(type);
    constexpr std::size_t kPiece = std::size_t(1) << 30;
    for (std::size_t begin = 0; begin < count; begin += kPiece) {
        const std::size_t n = std::min(kPiece, count - begin);
        OIIO::convert_pixel_values(from, static_cast<const unsigned char*>(samples) + begin * from.size(), OIIO::TypeDesc::FLOAT,
                                   heights.data() + begin, int(n));
    }
    for (std::size_t p = 0; p < count; ++p) check_height_sample(heights[p], p, width, what);
    return heights;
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
