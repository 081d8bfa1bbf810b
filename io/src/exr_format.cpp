// The .exr layout: a flipbook atlas of the slices, one channel per variant, metadata as attributes.
#include <Imath/half.h>
#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStdIO.h>
#include <ImfStringAttribute.h>
#include <ImfTestFile.h>

#include <algorithm>
#include <climits>
#include <cstdint>
#include <exception>
#include <new>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "formats.h"
#include "metadata_reader.h"
#include "reliefdf/runtime/error.h"
#include "reliefdf/io/exr_file_check.h"

namespace reliefdf::detail {
namespace {

namespace fs = std::filesystem;

// Attribute names (volume_schema.h): the shared fields under kExrAttributePrefix, parameters as
// "reliefdf:bake:<key>" and "reliefdf:<variant>:<key>".
std::string attribute(std::string_view name) { return std::string(kExrAttributePrefix) + std::string(name); }
const std::string kAttrFormatVersion(kExrFormatVersion);
const std::string kAttrWidth = attribute(kMetaWidth);
const std::string kAttrHeight = attribute(kMetaHeight);
const std::string kAttrSlices = attribute(kMetaSlices);
const std::string kAttrDepthTexels = attribute(kMetaDepthTexels);
const std::string kAttrWrap = attribute(kMetaWrap);
const std::string kAttrSource = attribute(kMetaSource);
const std::string kAttrAtlasCols(kExrAtlasCols);
const std::string kAttrAtlasRows(kExrAtlasRows);
const std::string kAttrVariants(kExrVariants);
const std::string kAttrSurface(kExrSurface);
const std::string kAttrBakePrefix = attribute(kMetaBakePrefix);

std::string variant_prefix(const std::string& variant) { return attribute(variant) + ":"; }

// The atlas is read and written one row of tiles (H scanlines) at a time, so the only buffer beside the
// grids is one band per channel.
struct Atlas {
    VolumeShape shape;
    AtlasLayout layout;
    int width = 0, height = 0;  // in pixels

    std::size_t band_size() const { return std::size_t(width) * std::size_t(shape.height); }
    // Frame buffer slice for band `row`; pixel (x, y) of the image is band[(y - row H) width + x].
    template <class T>
    Imf::Slice band_slice(std::vector<T>& band, int row) const {
        constexpr Imf::PixelType type = std::is_same_v<T, Imath::half> ? Imf::HALF : Imf::FLOAT;
        return Imf::Slice::Make(type, band.data(), Imath::V2i(0, row * shape.height), width, shape.height);
    }
    int tiles() const { return layout.cols * layout.rows; }
    // Calls f(k, j, band offset of texel (0, j) of slice k) for every slice of band `row`.
    template <class F>
    void for_each_slice_row(int row, F&& f) const {
        for_each_tile_row(row, shape.slices, f);
    }
    // The same for the first `count` tiles (slices or horizon azimuths).
    template <class F>
    void for_each_tile_row(int row, int count, F&& f) const {
        for (int col = 0; col < layout.cols; ++col) {
            const int k = row * layout.cols + col;
            if (k >= count) break;
            const std::size_t tile_x = std::size_t(col) * std::size_t(shape.width);
            for (int j = 0; j < shape.height; ++j) f(k, j, std::size_t(j) * std::size_t(width) + tile_x);
        }
    }
};

// The horizon map's channels: channel c holds azimuths c·T ... c·T + T - 1 in the T tiles of the atlas.
std::string horizon_channel(int c) { return kHorizonName + "." + std::to_string(c); }
int horizon_channels(const Atlas& atlas, int sectors) { return (sectors - 1) / atlas.tiles() + 1; }
// Calls f(s, j, band offset) for the texel rows of band `row` of horizon channel c.
template <class F>
void for_each_horizon_row(const Atlas& atlas, int sectors, int c, int row, F&& f) {
    const int first = c * atlas.tiles();
    atlas.for_each_tile_row(row, std::min(atlas.tiles(), sectors - first),
                            [&](int tile, int j, std::size_t offset) { f(first + tile, j, offset); });
}
std::size_t horizon_offset(const VolumeShape& shape, int s, int j) {
    return (std::size_t(s) * std::size_t(shape.height) + std::size_t(j)) * std::size_t(shape.width);
}

// --- writing ---

void insert_parameter(Imf::Header& header, const std::string& name, const ParameterValue& value) {
    struct Inserter {
        Imf::Header& header;
        const std::string& name;
        void operator()(std::int64_t v) const {
            if (v < INT_MIN || v > INT_MAX)
                throw Error("parameter '" + name + "' = " + std::to_string(v) +
                            " does not fit in a 32-bit EXR int attribute");
            header.insert(name, Imf::IntAttribute(static_cast<int>(v)));
        }
        void operator()(double v) const { header.insert(name, Imf::DoubleAttribute(v)); }
        void operator()(const std::string& v) const { header.insert(name, Imf::StringAttribute(v)); }
    };
    std::visit(Inserter{header, name}, value);
}

std::string join_names(const std::vector<Grid>& grids) {
    std::string names;
    for (const Grid& grid : grids) names += (names.empty() ? "" : ",") + grid.name;
    return names;
}

// T is the channels' pixel type: unlike InputFile, OutputFile does not convert between the frame buffer's
// type and the file's, so HALF output is converted here; write_volume has rounded every value down
// to a half already (VolumeWriteOptions::half), so the conversion is exact.
template <class T>
void write_pixels(Imf::OutputFile& file, const Volume& volume, const Atlas& atlas) {
    const VolumeShape& shape = volume.shape;
    std::vector<std::vector<T>> bands(volume.grids.size(), std::vector<T>(atlas.band_size()));
    // The surface stays FLOAT under --half: exact hits are computed against it. Tile 0 of row 0 holds
    // it; every other tile is 0.
    std::vector<float> surface(volume.surface_depth.empty() ? 0 : atlas.band_size(), 0.0f);
    for (int j = 0; j < shape.height && !surface.empty(); ++j)
        std::copy_n(volume.surface_depth.begin() + std::ptrdiff_t(std::size_t(j) * std::size_t(shape.width)), shape.width,
                    surface.begin() + std::ptrdiff_t(std::size_t(j) * std::size_t(atlas.width)));
    std::vector<std::vector<float>> horizon_bands(
        volume.horizon ? std::size_t(horizon_channels(atlas, volume.horizon->sectors())) : 0,
        std::vector<float>(atlas.band_size()));
    for (int row = 0; row < atlas.layout.rows; ++row) {
        Imf::FrameBuffer frame;
        if (!surface.empty()) {
            if (row == 1) std::ranges::fill(surface, 0.0f);
            frame.insert(std::string(kSurfaceName), atlas.band_slice(surface, row));
        }
        for (std::size_t g = 0; g < bands.size(); ++g) {
            const Grid& grid = volume.grids[g];
            // Only the last row can have unused tiles; they must be 0, not the previous row's texels.
            if (row == atlas.layout.rows - 1) std::ranges::fill(bands[g], T(0.0f));
            atlas.for_each_slice_row(row, [&](int k, int j, std::size_t offset) {
                const auto first = grid.values.begin() + std::ptrdiff_t(shape.index(0, j, k));
                std::transform(first, first + shape.width, bands[g].begin() + std::ptrdiff_t(offset),
                               [](float v) { return static_cast<T>(v); });
            });
            frame.insert(grid.name, atlas.band_slice(bands[g], row));
        }
        if (volume.horizon) {
            const HorizonMap& horizon = *volume.horizon;
            for (std::size_t c = 0; c < horizon_bands.size(); ++c) {
                std::ranges::fill(horizon_bands[c], 0.0f);  // unused tiles are 0
                for_each_horizon_row(atlas, horizon.sectors(), int(c), row, [&](int s, int j, std::size_t offset) {
                    std::copy_n(horizon.values().begin() + std::ptrdiff_t(horizon_offset(shape, s, j)), shape.width,
                                horizon_bands[c].begin() + std::ptrdiff_t(offset));
                });
                frame.insert(horizon_channel(int(c)), atlas.band_slice(horizon_bands[c], row));
            }
        }
        file.setFrameBuffer(frame);
        file.writePixels(shape.height);
    }
}

// --- reading ---

/// The header's attributes, as the shared MetadataReader sees them.
class HeaderAttributes final : public MetadataSource {
public:
    explicit HeaderAttributes(const Imf::Header& header) : header_(header) {}
    std::optional<Entry> find(const std::string& key) const override {
        const auto it = header_.find(key);
        if (it == header_.end()) return std::nullopt;
        const Imf::Attribute& a = it.attribute();
        Entry entry{std::nullopt, a.typeName()};
        if (const auto* v = dynamic_cast<const Imf::IntAttribute*>(&a)) entry.value = std::int64_t(v->value());
        else if (const auto* v = dynamic_cast<const Imf::DoubleAttribute*>(&a))
            entry.value = v->value();
        else if (const auto* v = dynamic_cast<const Imf::StringAttribute*>(&a))
            entry.value = v->value();
        return entry;
    }
    std::vector<std::string> keys() const override {
        std::vector<std::string> out;
        for (auto it = header_.begin(); it != header_.end(); ++it) out.emplace_back(it.name());
        return out;
    }
    std::string field(const std::string& key) const override { return "attribute '" + key + "'"; }
    std::string missing(const std::string& key) const override { return field(key) + " is missing"; }
    std::string subject() const override { return ""; }
    std::string integer_type() const override { return Imf::IntAttribute::staticTypeName(); }

private:
    const Imf::Header& header_;
};

std::vector<std::string> split_names(const std::string& list) {
    std::vector<std::string> names;
    for (std::string_view rest = list;;) {
        const auto comma = rest.find(',');
        names.emplace_back(rest.substr(0, comma));
        if (comma == std::string_view::npos) return names;
        rest.remove_prefix(comma + 1);
    }
}

// Why channel `name` of `header` cannot hold a full-resolution float grid (FLOAT, or HALF where
// `half_allowed`), or nullopt; `missing` names the channel's role when it is absent.
std::optional<std::string> channel_problem(const Imf::Header& header, const std::string& name, bool half_allowed,
                                           const std::string& missing) {
    const Imf::Channel* channel = header.channels().findChannel(name);
    if (channel == nullptr) return missing;
    if (half_allowed && channel->type != Imf::FLOAT && channel->type != Imf::HALF)
        return "channel '" + name + "' holds unsigned ints, expected float or half";
    if (!half_allowed && channel->type != Imf::FLOAT) return "channel '" + name + "' is not FLOAT";
    if (channel->xSampling != 1 || channel->ySampling != 1) return "channel '" + name + "' is subsampled";
    return std::nullopt;
}

/// What the header of a volume atlas says: the atlas, the volume without its values (shape, wrap,
/// source, bake parameters, grid names and parameters), and which optional channels it holds. Every
/// field is checked, and every channel the rows will read (channel_problem).
struct ExrVolumeHeader {
    Atlas atlas;
    Volume volume;
    bool has_surface = false;
    std::optional<HorizonHeader> horizon;
};

ExrVolumeHeader read_volume_header(const Imf::Header& header, const fs::path& path) {
    const HeaderAttributes attributes(header);
    const MetadataReader read(attributes, path);
    ExrVolumeHeader out;
    Volume& volume = out.volume;
    volume.format_version = read.format_version(kAttrFormatVersion);

    Atlas& atlas = out.atlas;
    VolumeShape& shape = atlas.shape;
    shape.width = read.dimension(kAttrWidth);
    shape.height = read.dimension(kAttrHeight);
    shape.slices = read.dimension(kAttrSlices);
    shape.depth_texels = read.real(kAttrDepthTexels);
    if (auto problem = shape_problem(shape)) throw_invalid(path, *problem);

    atlas.layout = atlas_layout(shape.slices);
    const std::int64_t cols = read.integer(kAttrAtlasCols), rows = read.integer(kAttrAtlasRows);
    if (cols != atlas.layout.cols || rows != atlas.layout.rows)
        throw_invalid(path, "atlas layout " + std::to_string(cols) + " x " + std::to_string(rows) + ", expected " +
                                std::to_string(atlas.layout.cols) + " x " + std::to_string(atlas.layout.rows) +
                                " for " + std::to_string(shape.slices) + " slices");
    const std::int64_t atlas_width = std::int64_t(shape.width) * cols;
    const std::int64_t atlas_height = std::int64_t(shape.height) * rows;
    const Imath::Box2i& window = header.dataWindow();
    if (window.min.x != 0 || window.min.y != 0 || window.max.x != atlas_width - 1 || window.max.y != atlas_height - 1)
        throw_invalid(path, "data window (" + std::to_string(window.min.x) + "," + std::to_string(window.min.y) +
                                ")-(" + std::to_string(window.max.x) + "," + std::to_string(window.max.y) +
                                ") does not match a " + std::to_string(cols) + " x " + std::to_string(rows) +
                                " atlas of " + std::to_string(shape.width) + " x " + std::to_string(shape.height) +
                                " slices");
    atlas.width = static_cast<int>(atlas_width);  // equal to a window coordinate + 1, so it fits
    atlas.height = static_cast<int>(atlas_height);

    volume.shape = shape;
    volume.wrap = read.wrap(kAttrWrap);
    volume.source = read.text(kAttrSource);

    if (const auto* flag = header.findTypedAttribute<Imf::IntAttribute>(kAttrSurface)) {
        if (flag->value() != 1) throw_invalid(path, "attribute '" + kAttrSurface + "' is " + std::to_string(flag->value()) + ", expected 1");
        if (auto problem = channel_problem(header, std::string(kSurfaceName), false, "the surface has no channel"))
            throw_invalid(path, *problem);
        out.has_surface = true;
    } else if (header.find(kAttrSurface) != header.end()) {
        throw_invalid(path, "attribute '" + kAttrSurface + "' is not an int");
    }
    // The horizon map: present when its sector count is.
    if (header.find(variant_prefix(kHorizonName) + kParamHorizonSectors) != header.end()) {
        out.horizon = read.horizon(variant_prefix(kHorizonName));
        if (auto problem = horizon_size_problem(shape, out.horizon->sectors)) throw_invalid(path, *problem);
        for (int c = 0; c < horizon_channels(atlas, out.horizon->sectors); ++c) {
            const std::string name = horizon_channel(c);
            if (auto problem = channel_problem(header, name, false, "the horizon map has no channel '" + name + "'"))
                throw_invalid(path, *problem);
        }
    }
    for (const std::string& name : split_names(read.text(kAttrVariants))) {
        if (is_reserved_name(name))
            throw_invalid(path, "attribute '" + kAttrVariants + "' lists the reserved name '" + name + "'");
        if (volume.find(name) != nullptr)
            throw_invalid(path, "attribute '" + kAttrVariants + "' lists '" + name + "' twice");
        if (auto problem = channel_problem(header, name, true, "variant '" + name + "' has no channel"))
            throw_invalid(path, *problem);
        volume.grids.emplace_back().name = name;
        if (header.channels().findChannel(name)->type == Imf::HALF) volume.value_bits = 16;
    }
    volume.bake = read.parameters(kAttrBakePrefix);
    for (Grid& grid : volume.grids) grid.parameters = read.parameters(variant_prefix(grid.name));
    return out;
}

/// The values of every channel the header named, one band of tiles (H scanlines) at a time, into
/// the grids, the surface samples and the horizon map of `header.volume`.
Volume read_volume_rows(Imf::InputFile& file, ExrVolumeHeader header, const fs::path& path) {
    const Atlas& atlas = header.atlas;
    const VolumeShape& shape = atlas.shape;
    Volume& volume = header.volume;
    const std::optional<HorizonHeader>& horizon = header.horizon;
    std::vector<std::vector<float>> horizon_bands(horizon ? std::size_t(horizon_channels(atlas, horizon->sectors)) : 0,
                                                  std::vector<float>(atlas.band_size()));
    std::vector<float> horizon_values(horizon ? std::size_t(shape.width) * std::size_t(shape.height) *
                                                    std::size_t(horizon->sectors)
                                              : 0);

    // The library converts HALF channels into these FLOAT slices.
    std::vector<std::vector<float>> bands(volume.grids.size(), std::vector<float>(atlas.band_size()));
    for (Grid& grid : volume.grids) grid.values.resize(shape.voxel_count());
    std::vector<float> surface(header.has_surface ? atlas.band_size() : 0);
    for (int row = 0; row < atlas.layout.rows; ++row) {
        Imf::FrameBuffer frame;
        for (std::size_t g = 0; g < bands.size(); ++g)
            frame.insert(volume.grids[g].name, atlas.band_slice(bands[g], row));
        if (header.has_surface && row == 0) frame.insert(std::string(kSurfaceName), atlas.band_slice(surface, 0));
        for (std::size_t c = 0; c < horizon_bands.size(); ++c)
            frame.insert(horizon_channel(int(c)), atlas.band_slice(horizon_bands[c], row));
        file.setFrameBuffer(frame);
        file.readPixels(row * shape.height, (row + 1) * shape.height - 1);
        if (header.has_surface && row == 0) {
            volume.surface_depth.resize(std::size_t(shape.width) * std::size_t(shape.height));
            for (int j = 0; j < shape.height; ++j)
                std::copy_n(surface.begin() + std::ptrdiff_t(std::size_t(j) * std::size_t(atlas.width)), shape.width,
                            volume.surface_depth.begin() + std::ptrdiff_t(std::size_t(j) * std::size_t(shape.width)));
        }
        for (std::size_t g = 0; g < bands.size(); ++g) {
            atlas.for_each_slice_row(row, [&](int k, int j, std::size_t offset) {
                std::copy_n(bands[g].begin() + std::ptrdiff_t(offset), shape.width,
                            volume.grids[g].values.begin() + std::ptrdiff_t(shape.index(0, j, k)));
            });
        }
        for (std::size_t c = 0; c < horizon_bands.size(); ++c)
            for_each_horizon_row(atlas, horizon->sectors, int(c), row, [&](int s, int j, std::size_t offset) {
                std::copy_n(horizon_bands[c].begin() + std::ptrdiff_t(offset), shape.width,
                            horizon_values.begin() + std::ptrdiff_t(horizon_offset(shape, s, j)));
            });
    }
    if (horizon)
        volume.horizon = make_horizon(shape, volume.wrap, horizon->sectors, horizon->min_elevation_deg,
                                      std::move(horizon_values), path);
    return std::move(volume);  // values are checked for finiteness by the caller
}

/// A volume atlas: the file's kind and OpenEXR's header bounded first (exr_file_check.h), then
/// the header, then the rows.
Volume read_exr_file(const fs::path& path) {
    bool tiled = false, deep = false, multi_part = false;
    if (!Imf::isOpenExrFile(path.c_str(), tiled, deep, multi_part))
        throw Error(quoted(path) + " is not a readable EXR file: not an OpenEXR image");
    // OpenEXR's C++ reader allocates what the headers declare before reading it (exr_file_check.h).
    if (auto problem = exr_file_problem(path)) throw Error(quoted(path) + " is not a readable EXR file: " + one_line(*problem));
    if (tiled || deep || multi_part)
        throw_invalid(path, std::string("it is a ") + (multi_part ? "multi-part" : deep ? "deep"
                                                                                        : "tiled") +
                                " image, expected single-part scanline");
    Imf::InputFile file(path.c_str());
    return read_volume_rows(file, read_volume_header(file.header(), path), path);
}

}  // namespace

void write_exr(const Volume& volume, std::ofstream& out, const std::string& file_name,
               const VolumeWriteOptions& options) {
    Atlas atlas;
    atlas.shape = volume.shape;
    atlas.layout = atlas_layout(volume.shape.slices);
    const std::int64_t atlas_width = std::int64_t(volume.shape.width) * atlas.layout.cols;
    const std::int64_t atlas_height = std::int64_t(volume.shape.height) * atlas.layout.rows;
    if (atlas_width > INT_MAX || atlas_height > INT_MAX)
        throw Error("the " + std::to_string(atlas_width) + " x " + std::to_string(atlas_height) +
                    " pixel atlas exceeds OpenEXR's limit of " + std::to_string(INT_MAX) + " pixels per axis");
    atlas.width = static_cast<int>(atlas_width);
    atlas.height = static_cast<int>(atlas_height);

    Imf::Header header(atlas.width, atlas.height);  // display and data window (0,0)-(w-1,h-1)
    header.compression() = Imf::ZIP_COMPRESSION;
    const Imf::PixelType pixel_type = options.half ? Imf::HALF : Imf::FLOAT;
    for (const Grid& grid : volume.grids) header.channels().insert(grid.name, Imf::Channel(pixel_type));
    if (!volume.surface_depth.empty()) {
        header.channels().insert(std::string(kSurfaceName), Imf::Channel(Imf::FLOAT));
        header.insert(kAttrSurface, Imf::IntAttribute(1));
    }
    const VolumeShape& shape = volume.shape;
    header.insert(kAttrFormatVersion, Imf::IntAttribute(kFormatVersion));
    header.insert(kAttrWidth, Imf::IntAttribute(shape.width));
    header.insert(kAttrHeight, Imf::IntAttribute(shape.height));
    header.insert(kAttrSlices, Imf::IntAttribute(shape.slices));
    header.insert(kAttrAtlasCols, Imf::IntAttribute(atlas.layout.cols));
    header.insert(kAttrAtlasRows, Imf::IntAttribute(atlas.layout.rows));
    header.insert(kAttrDepthTexels, Imf::DoubleAttribute(shape.depth_texels));
    header.insert(kAttrWrap, Imf::StringAttribute(std::string(to_string(volume.wrap))));
    header.insert(kAttrSource, Imf::StringAttribute(volume.source));
    header.insert(kAttrVariants, Imf::StringAttribute(join_names(volume.grids)));
    if (volume.horizon) {
        for (int c = 0; c < horizon_channels(atlas, volume.horizon->sectors()); ++c)
            header.channels().insert(horizon_channel(c), Imf::Channel(Imf::FLOAT));
        for (const auto& [key, value] : horizon_parameters(*volume.horizon))
            insert_parameter(header, variant_prefix(kHorizonName) + key, value);
    }
    for (const auto& [key, value] : volume.bake) insert_parameter(header, kAttrBakePrefix + key, value);
    for (const Grid& grid : volume.grids)
        for (const auto& [key, value] : grid.parameters)
            insert_parameter(header, variant_prefix(grid.name) + key, value);

    // Our stream, not a file name: OutputFile's destructor writes the line offset table and swallows any
    // error doing so; the caller checks the stream afterwards.
    Imf::StdOFStream stream(out, file_name.c_str());
    Imf::OutputFile file(stream, header);
    if (options.half)
        write_pixels<Imath::half>(file, volume, atlas);
    else
        write_pixels<float>(file, volume, atlas);
}

Volume read_exr(const fs::path& path) {
    try {
        return read_exr_file(path);
    } catch (const Error&) {
        throw;  // already complete
    } catch (const std::bad_alloc&) {
        throw;  // a large volume, not a broken file: the caller says so
    } catch (const std::exception& e) {
        throw Error(quoted(path) + " is not a readable EXR file: " + one_line(e.what()));
    }
}

}  // namespace reliefdf::detail
