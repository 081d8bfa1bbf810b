// The .vdb layout: one FloatGrid per variant, index space = voxel indices, transform to texel space.
#include <openvdb/io/Archive.h>
#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Dense.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <exception>
#include <fstream>
#include <istream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "file_bytes.h"
#include "formats.h"
#include "metadata_reader.h"
#include "vdb_trailer.h"
#include "zero_padded_input.h"
#include "reliefdf/runtime/error.h"

namespace reliefdf::detail {
namespace {

namespace fs = std::filesystem;

using DenseXyz = openvdb::tools::Dense<float, openvdb::tools::LayoutXYZ>;  // x fastest, as VolumeShape::index

std::string str(std::string_view text) { return std::string(text); }

openvdb::CoordBBox index_bbox(const VolumeShape& shape) {
    return {openvdb::Coord(0, 0, 0), openvdb::Coord(shape.width - 1, shape.height - 1, shape.slices - 1)};
}

// The horizon map's voxels: (i, j, s) for sample (i, j) and azimuth s.
openvdb::CoordBBox horizon_bbox(const VolumeShape& shape, int sectors) {
    return {openvdb::Coord(0, 0, 0), openvdb::Coord(shape.width - 1, shape.height - 1, sectors - 1)};
}

// Index (i, j, k) -> texel space (i + 0.5, j + 0.5, (k + 0.5) R/D): the geometry convention of volume.h,
// so that world space in any VDB tool is texel space.
openvdb::math::Transform::Ptr texel_transform(const VolumeShape& shape) {
    const double dz = shape.slice_thickness();
    openvdb::math::Transform::Ptr transform = openvdb::math::Transform::createLinearTransform(1.0);
    transform->preScale(openvdb::Vec3d(1.0, 1.0, dz));
    transform->postTranslate(openvdb::Vec3d(0.5, 0.5, 0.5 * dz));
    return transform;
}

void insert_parameter(openvdb::MetaMap& meta, const std::string& name, const ParameterValue& value) {
    struct Inserter {
        openvdb::MetaMap& meta;
        const std::string& name;
        void operator()(std::int64_t v) const { meta.insertMeta(name, openvdb::Int64Metadata(v)); }
        void operator()(double v) const { meta.insertMeta(name, openvdb::DoubleMetadata(v)); }
        void operator()(const std::string& v) const { meta.insertMeta(name, openvdb::StringMetadata(v)); }
    };
    std::visit(Inserter{meta, name}, value);
}

void insert_volume_metadata(openvdb::MetaMap& meta, const Volume& volume, const Grid& grid) {
    const VolumeShape& shape = volume.shape;
    meta.insertMeta(str(kMetaFormatVersion), openvdb::Int64Metadata(kFormatVersion));
    meta.insertMeta(str(kMetaVariant), openvdb::StringMetadata(grid.name));
    meta.insertMeta(str(kMetaWidth), openvdb::Int64Metadata(shape.width));
    meta.insertMeta(str(kMetaHeight), openvdb::Int64Metadata(shape.height));
    meta.insertMeta(str(kMetaSlices), openvdb::Int64Metadata(shape.slices));
    meta.insertMeta(str(kMetaDepthTexels), openvdb::DoubleMetadata(shape.depth_texels));
    meta.insertMeta(str(kMetaWrap), openvdb::StringMetadata(str(to_string(volume.wrap))));
    meta.insertMeta(str(kMetaSource), openvdb::StringMetadata(volume.source));
    for (const auto& [key, value] : volume.bake) insert_parameter(meta, str(kMetaBakePrefix) + key, value);
    for (const auto& [key, value] : grid.parameters) insert_parameter(meta, str(kMetaParamPrefix) + key, value);
}

// io::File writes through its own std::ofstream and never checks it afterwards, so a full disk would go
// unnoticed. The stream writer it uses is a protected member of Archive; this exposes it, with the same
// random-access layout (grid offsets) io::File writes, so the caller owns and checks the stream.
class CheckedStreamArchive final : public openvdb::io::Archive {
public:
    openvdb::io::Archive::Ptr copy() const override { return std::make_shared<CheckedStreamArchive>(*this); }
    void write_to(std::ostream& out, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta) const {
        Archive::write(out, grids, /*seekable=*/true, meta);
    }
};

// --- reading ---

std::string grid_label(const openvdb::GridBase& grid) { return "grid '" + grid.getName() + "'"; }

/// A grid's metadata, as the shared MetadataReader sees it.
class GridMetadata final : public MetadataSource {
public:
    explicit GridMetadata(const openvdb::GridBase& grid) : grid_(grid) {}
    std::optional<Entry> find(const std::string& key) const override {
        const openvdb::Metadata::ConstPtr meta = grid_[key];
        if (!meta) return std::nullopt;
        Entry entry{std::nullopt, meta->typeName()};
        if (const auto* v = dynamic_cast<const openvdb::Int64Metadata*>(meta.get())) entry.value = v->value();
        else if (const auto* v = dynamic_cast<const openvdb::DoubleMetadata*>(meta.get()))
            entry.value = v->value();
        else if (const auto* v = dynamic_cast<const openvdb::StringMetadata*>(meta.get()))
            entry.value = v->value();
        return entry;
    }
    std::vector<std::string> keys() const override {
        std::vector<std::string> out;
        for (auto it = grid_.beginMeta(); it != grid_.endMeta(); ++it) out.push_back(it->first);
        return out;
    }
    std::string field(const std::string& key) const override { return "metadata '" + key + "' of " + grid_label(grid_); }
    std::string missing(const std::string& key) const override { return grid_label(grid_) + " has no metadata '" + key + "'"; }
    std::string subject() const override { return grid_label(grid_) + " has "; }
    std::string integer_type() const override { return openvdb::Int64Metadata::staticTypeName(); }

private:
    const openvdb::GridBase& grid_;
};

// What one grid's metadata says about the volume; every grid carries all of it.
struct GridHeader {
    int format_version = 0;
    VolumeShape shape;
    WrapMode wrap = WrapMode::Repeat;
    std::string source;
    Parameters bake;
    Parameters parameters;
};

GridHeader read_header(const openvdb::GridBase& grid, const fs::path& path) {
    const GridMetadata meta(grid);
    const MetadataReader read(meta, path);
    GridHeader header;
    header.format_version = read.format_version(str(kMetaFormatVersion));
    const std::string variant = read.text(str(kMetaVariant));
    if (variant != grid.getName())
        throw_invalid(path, grid_label(grid) + " has metadata variant '" + variant + "', expected its name");
    header.shape.width = read.dimension(str(kMetaWidth));
    header.shape.height = read.dimension(str(kMetaHeight));
    header.shape.slices = read.dimension(str(kMetaSlices));
    header.shape.depth_texels = read.real(str(kMetaDepthTexels));
    header.wrap = read.wrap(str(kMetaWrap));
    header.source = read.text(str(kMetaSource));
    header.bake = read.parameters(kMetaBakePrefix);
    header.parameters = read.parameters(kMetaParamPrefix);
    return header;
}

void check_agreement(const GridHeader& a, const openvdb::GridBase& grid_a, const GridHeader& b,
                     const openvdb::GridBase& grid_b, const fs::path& path) {
    const char* field = a.format_version != b.format_version ? "format version"
                        : a.shape != b.shape                 ? "dimensions or depth_texels"
                        : a.wrap != b.wrap                   ? "wrap"
                        : a.source != b.source               ? "source"
                        : a.bake != b.bake                   ? "bake:* metadata"
                                                             : nullptr;
    if (field != nullptr)
        throw_invalid(path, grid_label(grid_a) + " and " + grid_label(grid_b) + " disagree on " + field);
}

void check_transform(const openvdb::GridBase& grid, const VolumeShape& shape, const fs::path& path) {
    const openvdb::math::Transform& transform = grid.constTransform();
    const double dz = shape.slice_thickness();
    // Comparing the images of the origin and of the unit steps (rather than just voxelSize()) also
    // rejects rotations and shears. Each world axis gets a tolerance relative to its voxel size.
    const openvdb::Vec3d scale(1.0, 1.0, dz);
    const openvdb::Vec3d origin = transform.indexToWorld(openvdb::Vec3d(0, 0, 0));
    const openvdb::Vec3d expected_origin(0.5, 0.5, 0.5 * dz);
    bool ok = transform.isLinear();
    const auto near = [&](const openvdb::Vec3d& actual, const openvdb::Vec3d& expected) {
        for (int c = 0; c < 3; ++c)
            if (!(std::abs(actual[c] - expected[c]) <= 1e-9 * scale[c])) return false;
        return true;
    };
    ok = ok && near(origin, expected_origin);
    for (int axis = 0; ok && axis < 3; ++axis) {
        openvdb::Vec3d step(0, 0, 0), expected(0, 0, 0);
        step[axis] = 1.0;
        expected[axis] = scale[axis];
        ok = near(transform.indexToWorld(step) - origin, expected);
    }
    if (!ok) {
        const openvdb::Vec3d size = transform.voxelSize();
        throw_invalid(path, grid_label(grid) + " does not map voxels to texel space: voxel size (" +
                                to_string(ParameterValue(size[0])) + ", " + to_string(ParameterValue(size[1])) + ", " +
                                to_string(ParameterValue(size[2])) + "), expected (1, 1, " +
                                to_string(ParameterValue(dz)) + ") with voxel (0,0,0) centred at (0.5, 0.5, " +
                                to_string(ParameterValue(0.5 * dz)) + ")");
    }
}

// OpenVDB's parse of an in-memory stream. Not io::File: it reads through its own std::ifstream, which
// it does not check, and on a truncated stream OpenVDB then runs away with garbage sizes; see
// zero_padded_input.h. io::Stream reads from our stream, and also keeps the grids in file order where
// io::File sorts them by name. The bytes are released before the grids are returned.
openvdb::GridPtrVecPtr parse_vdb_stream(std::string bytes, const fs::path& path) {
    std::stringbuf memory(std::move(bytes), std::ios::in | std::ios::binary);
    ZeroPaddedInput padded(memory, /*max_padding=*/std::size_t(1) << 20);
    std::istream in(&padded);
    // Past the padding limit, fail at once rather than with the garbage of unchecked reads.
    in.exceptions(std::ios::failbit | std::ios::badbit);
    const auto unreadable = [&](const std::string& reason) {
        return Error(quoted(path) + " is not a readable VDB file: " +
                     (padded.overran() ? "unexpected end of file (truncated?)" : one_line(reason)));
    };
    openvdb::GridPtrVecPtr grids;
    try {
        openvdb::io::Stream stream(in, /*delayLoad=*/false);
        grids = stream.getGrids();
    } catch (const std::exception& e) {
        throw unreadable(e.what());
    }
    if (padded.overran()) throw unreadable("");
    return grids;
}

// A verified trailer vouches for the shape and the grid count; the metadata must say the same.
void check_against_trailer(const Volume& volume, std::size_t grid_count, const VdbTrailer& trailer,
                           const fs::path& path) {
    if (volume.shape != trailer.shape || grid_count != trailer.grid_count)
        throw_invalid(path, "its metadata (" + std::to_string(grid_count) + " grids of " +
                                std::to_string(volume.shape.width) + " x " + std::to_string(volume.shape.height) +
                                " x " + std::to_string(volume.shape.slices) + ") disagrees with its integrity trailer (" +
                                std::to_string(trailer.grid_count) + " grids of " + std::to_string(trailer.shape.width) +
                                " x " + std::to_string(trailer.shape.height) + " x " +
                                std::to_string(trailer.shape.slices) + ")");
}

}  // namespace

void write_vdb(const Volume& volume, std::ofstream& out, const VolumeWriteOptions& options) {
    openvdb::initialize();
    const openvdb::CoordBBox bbox = index_bbox(volume.shape);
    const openvdb::math::Transform::Ptr transform = texel_transform(volume.shape);
    openvdb::GridCPtrVec grids;
    const std::size_t grids_written =
        volume.grids.size() + (volume.surface_depth.empty() ? 0 : 1) + (volume.horizon ? 1 : 0);
    for (const Grid& grid : volume.grids) {
        openvdb::FloatGrid::Ptr vdb = openvdb::FloatGrid::create(/*background=*/0.0f);
        vdb->setName(grid.name);
        vdb->setTransform(transform->copy());
        // Dense has no read-only flavour; copyFromDense only reads through this pointer.
        const DenseXyz dense(bbox, const_cast<float*>(grid.values.data()));
        // Tolerance 0: only exact zeros become background, so every value reads back bit for bit
        // (except -0, which reads back as +0).
        openvdb::tools::copyFromDense(dense, *vdb, /*tolerance=*/0.0f);
        insert_volume_metadata(*vdb, volume, grid);
        vdb->setSaveFloatAsHalf(options.half);
        grids.push_back(vdb);
    }
    if (!volume.surface_depth.empty()) {
        // The surface samples: a grid of one slice (k = 0), sparse where the relief touches the top.
        openvdb::FloatGrid::Ptr vdb = openvdb::FloatGrid::create(0.0f);
        vdb->setName(str(kSurfaceName));
        vdb->setTransform(transform->copy());
        const openvdb::CoordBBox plane(openvdb::Coord(0, 0, 0), openvdb::Coord(volume.shape.width - 1, volume.shape.height - 1, 0));
        const DenseXyz dense(plane, const_cast<float*>(volume.surface_depth.data()));
        openvdb::tools::copyFromDense(dense, *vdb, /*tolerance=*/0.0f);
        const Grid meta{str(kSurfaceName), {}, {}};
        insert_volume_metadata(*vdb, volume, meta);
        grids.push_back(vdb);  // always float: it is what exact hits are computed against
    }
    if (volume.horizon) {
        // The horizon map: one voxel slice per azimuth, always float (its tangents are rounded up).
        const HorizonMap& horizon = *volume.horizon;
        openvdb::FloatGrid::Ptr vdb = openvdb::FloatGrid::create(0.0f);
        vdb->setName(kHorizonName);
        vdb->setTransform(transform->copy());
        const DenseXyz dense(horizon_bbox(volume.shape, horizon.sectors()), const_cast<float*>(horizon.values().data()));
        openvdb::tools::copyFromDense(dense, *vdb, /*tolerance=*/0.0f);
        insert_volume_metadata(*vdb, volume, Grid{kHorizonName, horizon_parameters(horizon), {}});
        grids.push_back(vdb);
    }
    openvdb::MetaMap file_meta;
    file_meta.insertMeta(str(kMetaCreator), openvdb::StringMetadata("reliefdf"));
    // The trailer's checksum covers the whole stream, so the stream is assembled in memory first (the
    // archive seeks back to fill in grid offsets); the file then gets it and the trailer in two writes.
    std::ostringstream payload(std::ios::out | std::ios::binary);
    CheckedStreamArchive archive;
    archive.write_to(payload, grids, file_meta);
    if (!payload) throw Error("OpenVDB could not serialise the grids");
    grids.clear();  // the trees are no longer needed beside the serialised stream
    std::string bytes = std::move(payload).str();
    // OpenVDB's random file UUID would make every file differ; it becomes one derived from the rest.
    replace_vdb_uuid(bytes, archive.getUniqueTag());
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    const std::string trailer = encode_vdb_trailer(bytes, volume.shape, static_cast<std::uint32_t>(grids_written));
    out.write(trailer.data(), static_cast<std::streamsize>(trailer.size()));
}

namespace {

/// The grids of the file at `path` as OpenVDB parses them, from bytes read once and verified against
/// the integrity trailer first (so what OpenVDB parses is what was verified, even if the file changes
/// meanwhile), with the trailer; no grid, or two of one name, is refused.
std::pair<openvdb::GridPtrVecPtr, std::optional<VdbTrailer>> parse_vdb_file(const fs::path& path,
                                                                            const VolumeReadOptions& options) {
    std::string bytes = read_file_bytes(path);
    const std::optional<VdbTrailer> trailer = verify_vdb_trailer(bytes, path);
    if (trailer) {
        bytes.resize(trailer->payload_bytes);
    } else if (!options.allow_unverified_vdb) {
        throw Error(quoted(path) +
                    " has no reliefdf integrity trailer (written by another tool or an older reliefdf, "
                    "or damaged); read it with --unverified to trust OpenVDB's unchecked parser with it");
    }
    openvdb::GridPtrVecPtr grids = parse_vdb_stream(std::move(bytes), path);
    if (!grids || grids->empty()) throw_invalid(path, "the file has no grids");
    for (auto grid = grids->begin(); grid != grids->end(); ++grid) {
        const auto same_name = [&](const openvdb::GridBase::Ptr& other) { return other->getName() == (*grid)->getName(); };
        if (std::any_of(grids->begin(), grid, same_name))
            throw_invalid(path, "two grids are named '" + (*grid)->getName() + "'");
    }
    return {grids, trailer};
}

/// The active voxels of `grid`, which must lie inside `bbox`, with a finite background (inactive
/// voxels read as the background, so it must be a valid value as well).
openvdb::CoordBBox checked_active_box(const openvdb::FloatGrid& grid, const openvdb::CoordBBox& bbox, const fs::path& path) {
    const openvdb::CoordBBox active = grid.evalActiveVoxelBoundingBox();
    if (!active.empty() && !bbox.isInside(active))
        throw_invalid(path, grid_label(grid) + " has active voxels outside the volume (" +
                                std::to_string(active.min().x()) + ".." + std::to_string(active.max().x()) + ", " +
                                std::to_string(active.min().y()) + ".." + std::to_string(active.max().y()) + ", " +
                                std::to_string(active.min().z()) + ".." + std::to_string(active.max().z()) + ")");
    if (!std::isfinite(grid.background())) throw_invalid(path, grid_label(grid) + " has a non-finite background value");
    return active;
}

/// The values of `grid` over `bbox`, x fastest, into `out` (bbox.volume() floats); the grid's tree is
/// cleared after, as the dense copy replaces it.
void copy_values_and_clear(openvdb::GridBase& base, const openvdb::CoordBBox& bbox, float* out) {
    auto& grid = static_cast<openvdb::FloatGrid&>(base);
    DenseXyz dense(bbox, out);
    openvdb::tools::copyToDense(grid, dense);
    grid.clear();
}

}  // namespace

Volume read_vdb(const fs::path& path, const VolumeReadOptions& options) {
    openvdb::initialize();
    const auto [grids, trailer] = parse_vdb_file(path, options);

    Volume volume;
    GridHeader first;
    for (std::size_t g = 0; g < grids->size(); ++g) {
        const openvdb::GridBase& base = *(*grids)[g];
        const auto* grid = dynamic_cast<const openvdb::FloatGrid*>(&base);
        if (grid == nullptr)
            throw_invalid(path, grid_label(base) + " holds " + base.valueType() + " values, expected float");
        GridHeader header = read_header(*grid, path);
        if (g == 0) {
            if (auto problem = shape_problem(header.shape)) throw_invalid(path, *problem);
            first = header;
            volume.format_version = header.format_version;
            volume.shape = header.shape;
            volume.wrap = header.wrap;
            volume.source = header.source;
            volume.bake = header.bake;
        } else {
            check_agreement(first, *(*grids)[0], header, *grid, path);
        }
        check_transform(*grid, volume.shape, path);

        if (grid->getName() == kSurfaceName) {
            const openvdb::CoordBBox active = checked_active_box(*grid, index_bbox(volume.shape), path);
            if (!active.empty() && active.max().z() > 0)
                throw_invalid(path, grid_label(*grid) + " has active voxels beyond its single slice");
            const openvdb::CoordBBox plane(openvdb::Coord(0, 0, 0),
                                           openvdb::Coord(volume.shape.width - 1, volume.shape.height - 1, 0));
            volume.surface_depth.resize(std::size_t(volume.shape.width) * std::size_t(volume.shape.height));
            copy_values_and_clear(*(*grids)[g], plane, volume.surface_depth.data());
        } else if (grid->getName() == kHorizonName) {
            const GridMetadata meta(*grid);
            const HorizonHeader horizon = MetadataReader(meta, path).horizon(kMetaParamPrefix);
            if (auto problem = horizon_size_problem(volume.shape, horizon.sectors)) throw_invalid(path, *problem);
            const openvdb::CoordBBox bbox = horizon_bbox(volume.shape, horizon.sectors);
            checked_active_box(*grid, bbox, path);
            std::vector<float> values(std::size_t(bbox.volume()));
            copy_values_and_clear(*(*grids)[g], bbox, values.data());
            volume.horizon = make_horizon(volume.shape, volume.wrap, horizon.sectors, horizon.min_elevation_deg,
                                          std::move(values), path);
        } else {
            const openvdb::CoordBBox bbox = index_bbox(volume.shape);
            checked_active_box(*grid, bbox, path);
            if (grid->saveFloatAsHalf()) volume.value_bits = 16;
            Grid& out = volume.grids.emplace_back();
            out.name = grid->getName();
            out.parameters = std::move(header.parameters);
            out.values.resize(volume.shape.voxel_count());
            copy_values_and_clear(*(*grids)[g], bbox, out.values.data());
        }
    }
    if (trailer) check_against_trailer(volume, grids->size(), *trailer, path);
    return volume;  // values are checked for finiteness by the caller
}

}  // namespace reliefdf::detail
