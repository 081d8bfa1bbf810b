#pragma once
// Images the CLI writes (heat maps, plots, renders), encoded by OpenImageIO and written atomically.
#include <OpenImageIO/imagebuf.h>

#include <string>
#include <vector>

namespace reliefdf::cli {

/// Maps t in [0, 1] to a perceptually ordered ramp (dark blue -> teal -> yellow), for heat maps.
void ramp(double t, float rgb[3]);

/// Writes `image` through write_file_atomically, the one path every file reliefdf writes takes, in
/// the format `format_name` names ("png", "openexr"). OIIO encodes into memory: ImageBuf::write with
/// a write proxy is the same encoder and the same settings as ImageBuf::write to a file, so the bytes
/// do not depend on where they go.
void write_image(OIIO::ImageBuf& image, const std::string& path, const std::string& format_name);

/// Writes per-pixel fetch counts (row-major, -1 for pixels without a ray) as a PNG heat map: the ramp
/// from 0 to the 99th percentile of the view (the rest saturate), so that maps with few steps still
/// show structure; pixels without a ray are dark grey.
void write_fetch_heatmap(const std::vector<int>& fetches, int width, int height, const std::string& path);

inline void write_png(OIIO::ImageBuf& image, const std::string& path) { write_image(image, path, "png"); }

}  // namespace reliefdf::cli
