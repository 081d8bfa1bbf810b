#include "image_output.h"

#include <OpenImageIO/filesystem.h>

#include <algorithm>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "reliefdf/atomic_file.h"

namespace reliefdf::cli {

void ramp(double t, float rgb[3]) {
    static const float stops[5][3] = {{0.27f, 0.00f, 0.33f}, {0.23f, 0.32f, 0.55f}, {0.13f, 0.57f, 0.55f},
                                      {0.37f, 0.79f, 0.38f}, {0.99f, 0.91f, 0.14f}};
    t = std::clamp(t, 0.0, 1.0) * 4;
    const int i = std::min(3, int(t));
    const double f = t - i;
    for (int c = 0; c < 3; ++c) rgb[c] = float(stops[i][c] + f * (stops[i + 1][c] - stops[i][c]));
}

void write_image(OIIO::ImageBuf& image, const std::string& path, const std::string& format_name) {
    write_file_atomically(path, [&](std::ofstream& out) {
        std::vector<unsigned char> bytes;
        OIIO::Filesystem::IOVecOutput proxy(bytes);
        image.set_write_ioproxy(&proxy);
        // `format_name` picks the encoder; `path` is only a name to it, as the bytes go to the proxy.
        const bool encoded = image.write(path, OIIO::TypeUnknown, format_name);
        image.set_write_ioproxy(nullptr);  // the proxy dies with this scope
        if (!encoded) throw std::runtime_error(image.geterror());
        out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    });
}

void write_fetch_heatmap(const std::vector<int>& fetches, int width, int height, const std::string& path) {
    std::vector<int> seen;
    for (int s : fetches)
        if (s >= 0) seen.push_back(s);
    std::sort(seen.begin(), seen.end());
    const double scale = seen.empty() ? 1.0 : std::max(1, seen[seen.size() * 99 / 100]);
    OIIO::ImageBuf image(OIIO::ImageSpec(width, height, 3, OIIO::TypeDesc::UINT8));
    for (int py = 0; py < height; ++py)
        for (int px = 0; px < width; ++px) {
            const int s = fetches[std::size_t(py) * std::size_t(width) + std::size_t(px)];
            float rgb[3] = {0.1f, 0.1f, 0.1f};
            if (s >= 0) ramp(double(s) / scale, rgb);
            image.setpixel(px, py, rgb);
        }
    write_png(image, path);
}

}  // namespace reliefdf::cli
