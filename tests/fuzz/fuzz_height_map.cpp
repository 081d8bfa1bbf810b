// libFuzzer target: the height-map loader (OpenImageIO behind it) on arbitrary bytes. The first byte
// picks the file extension (the loader picks the reader by content, but Targa, which has no
// signature, by extension; .psd and .dds exercise the refusal of other formats); the rest is the
// file. Every input must load as heights in [0, 1] or throw reliefdf::Error.
#include <array>
#include <cstddef>
#include <cstdint>

#include "fuzz_input_file.h"
#include "reliefdf/image/height_map_loader.h"
#include "reliefdf/runtime/error.h"

namespace {
constexpr std::array<const char*, 10> kExtensions = {".png", ".tga", ".exr", ".tif", ".jpg",
                                                     ".pgm", ".bmp", ".hdr", ".psd", ".dds"};
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return 0;
    const std::filesystem::path path =
        reliefdf::fuzz::write_input_file(data + 1, size - 1, kExtensions[data[0] % kExtensions.size()]);
    reliefdf::HeightMapOptions options;
    options.max_pixels = std::size_t(1) << 22;  // the harness's memory limit, as --max-voxels would set it
    if (data[0] & 0x80) options.resize = std::pair(17, 9);
    try {
        const reliefdf::HeightMap map = reliefdf::load_height_map(path, options);
        if (map.heights.size() != std::size_t(map.width) * std::size_t(map.height)) __builtin_trap();
        for (const float h : map.heights)
            if (!(h >= 0.0f && h <= 1.0f)) __builtin_trap();
    } catch (const reliefdf::Error&) {
    }
    return 0;
}
