#pragma once
// Images the CLI writes (heat maps, plots, renders), encoded by OpenImageIO and written atomically.
#include <OpenImageIO/imagebuf.h>

#include <string>
#include <vector>

namespace reliefdf::cli {

/// Maps t in [0, 1] to a perceptually ordered ramp (dark blue -> teal -> yellow), for heat maps.
void ramp(double t, float rgb[3]);

/// `image` encoded in the format `format_name` names ("png", "openexr"), as the file `path` would hold
/// it. OIIO encodes PNG into memory: ImageBuf::write with a write proxy is the same encoder and the
/// same settings as ImageBuf::write to a file, so the bytes do not depend on where they go. OpenEXR
/// encodes "openexr" (float channels, ZIP), so that no time stamp goes into the header. The same image
/// gives the same bytes in either format. Throws std::runtime_error with the encoder's message.
std::vector<unsigned char> encode_image(OIIO::ImageBuf& image, const std::string& path, const std::string& format_name);

/// Writes encode_image's bytes through write_file_atomically, the one path every file reliefdf
/// writes takes.
void write_image(OIIO::ImageBuf& image, const std::string& path, const std::string& format_name);

/// The top of a heat map's ramp for per-pixel fetch counts (row-major, -1 for pixels without a ray):
/// their 99th percentile, at least 1, so that maps with few steps still show structure.
int heatmap_scale(const std::vector<int>& fetches);

/// The heat map of per-pixel fetch counts: the ramp from 0 to `scale` (larger counts saturate),
/// pixels without a ray dark grey. With a `label`, a colour bar under the image carries the scale's
/// numbers and the label.
OIIO::ImageBuf fetch_heatmap(const std::vector<int>& fetches, int width, int height, int scale, const std::string& label = "");

/// fetch_heatmap on the view's own heatmap_scale and without a bar (the same size as the render it
/// belongs to).
OIIO::ImageBuf view_fetch_heatmap(const std::vector<int>& fetches, int width, int height);

/// Images side by side on a white sheet, in order, top-aligned, 8 pixels apart.
OIIO::ImageBuf side_by_side(const std::vector<OIIO::ImageBuf>& images);

/// A TrueType font for labels: DejaVu Sans (Debian's fonts-dejavu-core, which the install script
/// pulls in), else whatever OIIO finds by that name. Without a usable font OIIO's render_text fails
/// softly and the labels are left out.
std::string label_font();

inline void write_png(OIIO::ImageBuf& image, const std::string& path) { write_image(image, path, "png"); }

}  // namespace reliefdf::cli
