#pragma once
// The page of `reliefdf view`: one self-contained HTML file that draws a baked volume with the GLSL
// tracer (runtime/shaders/reliefdf_trace.glsl) in WebGL2. It carries the stacked grids (an R16F or
// R32F 3D texture), the surface samples (R32F), the colour texture's mip pyramid (RGB16F, the levels
// MipPyramid builds), the page's script and shaders, all embedded at build time (cli/view/).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "reliefdf/runtime/relief_tracer.h"
#include "reliefdf/runtime/texture/mip_pyramid.h"
#include "reliefdf/runtime/volume.h"

namespace reliefdf::cli {

/// How the page stores the grids' values.
enum class ViewGridFormat {
    R16F,  ///< 16-bit floats, each value rounded down (half_at_most), so every lookup stays a lower bound
    R32F,  ///< the file's 32-bit floats; hardware filtering of them needs OES_texture_float_linear
};
std::optional<ViewGridFormat> parse_view_grid_format(std::string_view text);
std::string_view to_string(ViewGridFormat format);

/// The sizes a page may hold, checked before anything is encoded.
struct ViewPageLimits {
    /// Width, height and stacked slices of the volume texture: WebGL2's MAX_3D_TEXTURE_SIZE on common
    /// desktop GPUs and SwiftShader (the specification's minimum is 256; the page checks its own).
    int max_3d_texture = 2048;
    /// Sides of the colour texture's level 0 (MAX_TEXTURE_SIZE; WebGL2 guarantees 2048).
    int max_2d_texture = 4096;
    /// The whole page: the binary textures take 4/3 of their bytes in base64.
    std::uint64_t max_bytes = std::uint64_t(256) << 20;
};

struct ViewPageContent {
    const Volume& volume;
    const ReliefTracer& tracer;  ///< over `volume`: the grids and cone it steps
    const MipPyramid* colour = nullptr;
    ViewGridFormat format = ViewGridFormat::R16F;
    std::string title;  ///< the page's title (the map's file name)
};

/// The bytes make_view_page writes for `content`, without encoding anything.
std::uint64_t view_page_size(const ViewPageContent& content);

/// The page. Throws reliefdf::Error with one line when a texture exceeds `limits` or the page would
/// be larger than limits.max_bytes, and for refined or cone grids baked for nearest lookups (the
/// shader reads grids trilinearly only).
std::string make_view_page(const ViewPageContent& content, const ViewPageLimits& limits = {});

}  // namespace reliefdf::cli
