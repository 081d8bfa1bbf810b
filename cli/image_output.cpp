#include "image_output.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <ImfStdIO.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "reliefdf/io/atomic_file.h"

namespace reliefdf::cli {

void ramp(double t, float rgb[3]) {
    static const float stops[5][3] = {{0.27f, 0.00f, 0.33f}, {0.23f, 0.32f, 0.55f}, {0.13f, 0.57f, 0.55f}, {0.37f, 0.79f, 0.38f}, {0.99f, 0.91f, 0.14f}};
    t = std::clamp(t, 0.0, 1.0) * 4;
    const int i = std::min(3, int(t));
    const double f = t - i;
    for (int c = 0; c < 3; ++c) rgb[c] = float(stops[i][c] + f * (stops[i + 1][c] - stops[i][c]));
}

namespace {

// `image` as OpenEXR: its channels as FLOAT, ZIP-compressed scanlines (level 4), the header OpenImageIO
// writes but for the time stamp. OpenImageIO 2.4's OpenEXR writer puts the clock time into every header
// (capDate) that is not given a DateTime of its own, so its files of the same pixels differ from second
// to second.
std::vector<unsigned char> encode_exr(const OIIO::ImageBuf& image) {
    const OIIO::ImageSpec& spec = image.spec();
    const std::size_t channels = std::size_t(spec.nchannels), row = std::size_t(spec.width) * channels;
    std::vector<float> pixels(row * std::size_t(spec.height));
    if (!image.get_pixels(image.roi(), OIIO::TypeDesc::FLOAT, pixels.data())) throw std::runtime_error(image.geterror());
    Imf::Header header(spec.width, spec.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    header.zipCompressionLevel() = 4;
    Imf::FrameBuffer frame;
    for (std::size_t c = 0; c < channels; ++c) {
        const std::string name(spec.channel_name(int(c)));
        header.channels().insert(name, Imf::Channel(Imf::FLOAT));
        frame.insert(name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels.data() + c), channels * sizeof(float),
                                      row * sizeof(float)));
    }
    Imf::StdOSStream stream;
    {
        // OutputFile's destructor writes the offset table: the bytes are whole once it is gone.
        Imf::OutputFile file(stream, header);
        file.setFrameBuffer(frame);
        file.writePixels(spec.height);
    }
    const std::string bytes = stream.str();
    return std::vector<unsigned char>(bytes.begin(), bytes.end());
}

}  // namespace

std::vector<unsigned char> encode_image(OIIO::ImageBuf& image, const std::string& path, const std::string& format_name) {
    if (format_name == "openexr") return encode_exr(image);
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput proxy(bytes);
    image.set_write_ioproxy(&proxy);
    // `format_name` picks the encoder; `path` is only a name to it, as the bytes go to the proxy.
    const bool encoded = image.write(path, OIIO::TypeUnknown, format_name);
    image.set_write_ioproxy(nullptr);  // the proxy dies with this scope
    if (!encoded) throw std::runtime_error(image.geterror());
    return bytes;
}

void write_image(OIIO::ImageBuf& image, const std::string& path, const std::string& format_name) {
    write_file_atomically(path, [&](std::ofstream& out) {
        const std::vector<unsigned char> bytes = encode_image(image, path, format_name);
        out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    });
}

int heatmap_scale(const std::vector<int>& fetches) {
    std::vector<int> seen;
    for (int s : fetches)
        if (s >= 0) seen.push_back(s);
    if (seen.empty()) return 1;
    const auto p99 = seen.begin() + std::ptrdiff_t(seen.size() * 99 / 100);
    std::nth_element(seen.begin(), p99, seen.end());
    return std::max(1, *p99);
}

std::string label_font() {
    for (const char* path : {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/local/share/fonts/DejaVuSans.ttf"})
        if (std::filesystem::exists(path)) return path;
    return "DejaVuSans";
}

namespace {

constexpr int kBarHeight = 64;  // the colour bar, its numbers and the label under a heat map

void draw_colour_bar(OIIO::ImageBuf& image, int top, int width, int scale, const std::string& label) {
    const float white[3] = {1, 1, 1}, black[3] = {0.1f, 0.1f, 0.1f};
    OIIO::ImageBufAlgo::fill(image, white, OIIO::ROI(0, width, top, top + kBarHeight));
    const int x0 = 16, x1 = width - 16, y0 = top + 8, y1 = top + 20;
    for (int x = x0; x < x1; ++x) {
        float rgb[3];
        ramp(double(x - x0) / double(x1 - 1 - x0), rgb);
        OIIO::ImageBufAlgo::fill(image, rgb, OIIO::ROI(x, x + 1, y0, y1));
    }
    const std::string font = label_font();
    using AX = OIIO::ImageBufAlgo::TextAlignX;
    using AY = OIIO::ImageBufAlgo::TextAlignY;
    const auto text = [&](int x, int y, const std::string& s, AX align) {
        OIIO::ImageBufAlgo::render_text(image, x, y, s, 13, font, black, align, AY::Center);
    };
    text(x0, y1 + 10, "0", AX::Left);
    if (scale >= 2) text((x0 + x1) / 2, y1 + 10, std::to_string(scale / 2), AX::Center);
    text(x1, y1 + 10, ">= " + std::to_string(scale), AX::Right);
    text(width / 2, y1 + 30, label, AX::Center);
}

}  // namespace

OIIO::ImageBuf fetch_heatmap(const std::vector<int>& fetches, int width, int height, int scale, const std::string& label) {
    const int bar = label.empty() ? 0 : kBarHeight;
    OIIO::ImageBuf image(OIIO::ImageSpec(width, height + bar, 3, OIIO::TypeDesc::UINT8));
    for (int py = 0; py < height; ++py)
        for (int px = 0; px < width; ++px) {
            const int s = fetches[std::size_t(py) * std::size_t(width) + std::size_t(px)];
            float rgb[3] = {0.1f, 0.1f, 0.1f};
            if (s >= 0) ramp(double(s) / double(std::max(scale, 1)), rgb);
            image.setpixel(px, py, rgb);
        }
    if (bar > 0) draw_colour_bar(image, height, width, scale, label);
    return image;
}

OIIO::ImageBuf view_fetch_heatmap(const std::vector<int>& fetches, int width, int height) {
    return fetch_heatmap(fetches, width, height, heatmap_scale(fetches));
}

OIIO::ImageBuf side_by_side(const std::vector<OIIO::ImageBuf>& images) {
    constexpr int kGap = 8;
    int width = kGap, height = 0;
    for (const OIIO::ImageBuf& image : images) {
        width += image.spec().width + kGap;
        height = std::max(height, image.spec().height);
    }
    OIIO::ImageBuf sheet(OIIO::ImageSpec(width, height + 2 * kGap, 3, OIIO::TypeDesc::UINT8));
    const float white[3] = {1, 1, 1};
    OIIO::ImageBufAlgo::fill(sheet, white);
    int x = kGap;
    for (const OIIO::ImageBuf& image : images) {
        OIIO::ImageBufAlgo::paste(sheet, x, kGap, 0, 0, image);
        x += image.spec().width + kGap;
    }
    return sheet;
}

}  // namespace reliefdf::cli
