// Writes the sample height maps in data/ (16-bit PNG, tileable, 1 = top of the relief) and the sample
// colour textures (8-bit sRGB PNG, tileable).
// Deterministic: the same files on every machine. Usage: reliefdf_make_samples OUTPUT_DIR [SIZE]
#include <OpenImageIO/imageio.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "sample_maps.h"

namespace {

bool write_map(const std::string& path, int size, reliefdf::samples::HeightFunction height) {
    const std::vector<std::uint16_t> pixels = reliefdf::samples::render_u16(height, size);
    auto out = OIIO::ImageOutput::create(path);
    if (!out) return false;
    OIIO::ImageSpec spec(size, size, 1, OIIO::TypeDesc::UINT16);
    spec.attribute("oiio:ColorSpace", "Linear");  // heights are data, not colour
    return out->open(path, spec) && out->write_image(OIIO::TypeDesc::UINT16, pixels.data()) && out->close();
}

bool write_texture(const std::string& path, int size, reliefdf::samples::ColorFunction color) {
    const std::vector<std::uint8_t> pixels = reliefdf::samples::render_rgb8(color, size);
    auto out = OIIO::ImageOutput::create(path);
    if (!out) return false;
    OIIO::ImageSpec spec(size, size, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:ColorSpace", "sRGB");
    return out->open(path, spec) && out->write_image(OIIO::TypeDesc::UINT8, pixels.data()) && out->close();
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2 || argc > 3) {
        std::fprintf(stderr, "usage: %s OUTPUT_DIR [SIZE]\n", argv[0]);
        return 2;
    }
    const std::string dir = argv[1];
    const int size = argc == 3 ? std::atoi(argv[2]) : 256;
    if (size < 1 || size > 16384) {
        std::fprintf(stderr, "error: SIZE must be in [1, 16384]\n");
        return 2;
    }
    for (const auto& [name, height] : reliefdf::samples::kSampleMaps) {
        const std::string path = dir + "/" + std::string(name) + ".png";
        if (!write_map(path, size, height)) {
            std::fprintf(stderr, "error: cannot write %s: %s\n", path.c_str(), OIIO::geterror().c_str());
            return 1;
        }
    }
    for (const auto& [name, color] : reliefdf::samples::kSampleTextures) {
        const std::string path = dir + "/" + std::string(name) + ".png";
        if (!write_texture(path, size, color)) {
            std::fprintf(stderr, "error: cannot write %s: %s\n", path.c_str(), OIIO::geterror().c_str());
            return 1;
        }
    }
    return 0;
}
