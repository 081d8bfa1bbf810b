// Tests of reliefdf/io/volume_io.h: round trips through .vdb and .exr, atomic writes, malformed inputs.
#include <gtest/gtest.h>

#include <Imath/half.h>
#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openssl/sha.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "reliefdf/io/atomic_file.h"
#include "reliefdf/runtime/error.h"
#include "reliefdf/io/volume_io.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;
using namespace reliefdf;
using test::read_bytes;
using test::write_bytes;

// --- fixtures and helpers ---

Grid make_grid(const std::string& name, const VolumeShape& shape, unsigned seed) {
    Grid grid;
    grid.name = name;
    grid.parameters = {{"method", std::string("lower_envelope_bound")},
                       {"lateral_subdivision", std::int64_t(4)},
                       {"epsilon", 1.0e-3}};
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> value(0.0f, 40.0f);
    std::bernoulli_distribution zero(0.3);  // zeros become VDB background: they must still read back
    grid.values.resize(shape.voxel_count());
    for (float& v : grid.values) v = zero(rng) ? 0.0f : value(rng);
    return grid;
}

Volume make_volume(int width, int height, int slices, std::vector<std::string> names = {"donnelly", "refined"}) {
    Volume volume;
    volume.shape = {width, height, slices, 0.1 * slices + 0.37};  // slice thickness not a nice binary fraction
    volume.wrap = WrapMode::Clamp;
    volume.source = "rocks height.png";
    volume.bake = {{"invert", std::int64_t(1)},
                   {"channel", std::string("luminance")},
                   {"gamma", 2.2},
                   {"source_width", std::int64_t(-123456789)}};
    unsigned seed = 1;
    for (const std::string& name : names) volume.grids.push_back(make_grid(name, volume.shape, seed++));
    return volume;
}

void expect_same_metadata(const Volume& actual, const Volume& expected) {
    EXPECT_EQ(actual.shape, expected.shape);
    EXPECT_EQ(actual.wrap, expected.wrap);
    EXPECT_EQ(actual.source, expected.source);
    EXPECT_EQ(actual.bake, expected.bake);
    ASSERT_EQ(actual.grids.size(), expected.grids.size());
    for (std::size_t g = 0; g < expected.grids.size(); ++g) {
        EXPECT_EQ(actual.grids[g].name, expected.grids[g].name);
        EXPECT_EQ(actual.grids[g].parameters, expected.grids[g].parameters);
        EXPECT_EQ(actual.grids[g].values.size(), expected.grids[g].values.size());
    }
}

void expect_same_volume(const Volume& actual, const Volume& expected) {
    expect_same_metadata(actual, expected);
    for (std::size_t g = 0; g < std::min(actual.grids.size(), expected.grids.size()); ++g)
        EXPECT_EQ(actual.grids[g].values, expected.grids[g].values) << "grid " << expected.grids[g].name;
}

// The error read_volume(path) throws, or "" if it does not.
std::string read_error(const fs::path& path, const VolumeReadOptions& options = {}) {
    try {
        read_volume(path, options);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

std::string write_error(const Volume& volume, const fs::path& path, const VolumeWriteOptions& options = {}) {
    try {
        write_volume(volume, path, options);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

// A read failure must name the file, explain itself on one line, and not be an unrelated exception.
void expect_read_error(const fs::path& path, const std::string& fragment, const VolumeReadOptions& options = {}) {
    const std::string message = read_error(path, options);
    ASSERT_FALSE(message.empty()) << path << " was accepted";
    EXPECT_NE(message.find("'" + path.string() + "'"), std::string::npos) << message;
    EXPECT_NE(message.find(fragment), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

class VolumeIo : public ::testing::Test {
protected:
    std::vector<std::string> directory_entries() const {
        std::vector<std::string> names;
        for (const auto& entry : fs::directory_iterator(dir_)) names.push_back(entry.path().filename().string());
        std::ranges::sort(names);
        return names;
    }

    const test::TempDir temp_{"reliefdf-volume-io"};
    const fs::path dir_ = temp_.path();
};

// --- round trips ---

struct RoundTripCase {
    std::string extension;
    int width, height, slices;
};

void PrintTo(const RoundTripCase& c, std::ostream* os) {
    *os << c.extension << " " << c.width << "x" << c.height << "x" << c.slices;
}

class RoundTrip : public VolumeIo, public ::testing::WithParamInterface<RoundTripCase> {};

TEST_P(RoundTrip, FloatValuesAndMetadataAreExact) {
    const RoundTripCase& c = GetParam();
    const Volume volume = make_volume(c.width, c.height, c.slices);
    const fs::path path = dir_ / ("volume" + c.extension);
    write_volume(volume, path);
    expect_same_volume(read_volume(path), volume);
    EXPECT_EQ(directory_entries(), std::vector<std::string>{path.filename().string()});  // no temporary left
}

TEST_P(RoundTrip, HalfValuesAreTheLargestHalvesAtOrBelowThem) {
    const RoundTripCase& c = GetParam();
    Volume volume = make_volume(c.width, c.height, c.slices);
    volume.grids[0].values[0] = -0.3f;  // negative values (refined maps go down to -m) round down too
    const fs::path path = dir_ / ("volume" + c.extension);
    write_volume(volume, path, {.half = true});
    const Volume read = read_volume(path);
    expect_same_metadata(read, volume);
    for (std::size_t g = 0; g < volume.grids.size(); ++g)
        for (std::size_t n = 0; n < volume.grids[g].values.size(); ++n) {
            const float original = volume.grids[g].values[n], stored = read.grids[g].values[n];
            // A half, at or below the original, and no half lies strictly between them.
            ASSERT_EQ(static_cast<float>(Imath::half(stored)), stored) << "grid " << volume.grids[g].name << " voxel " << n;
            ASSERT_LE(stored, original) << "grid " << volume.grids[g].name << " voxel " << n;
            Imath::half next(stored);
            next.setBits(stored >= 0 ? static_cast<unsigned short>(next.bits() + 1)
                                     : static_cast<unsigned short>(next.bits() == 0x8000 ? 0x0001 : next.bits() - 1));
            ASSERT_GT(static_cast<float>(next), original) << "grid " << volume.grids[g].name << " voxel " << n;
        }
}

TEST(HalfAtMost, RoundsTowardMinusInfinityOntoHalves) {
    EXPECT_EQ(half_at_most(1.0f), 1.0f);
    EXPECT_EQ(half_at_most(0.0f), 0.0f);
    // Halves next to 1 are 2^-10 apart; round to nearest would give 1 + 2^-10 for the last two.
    EXPECT_EQ(half_at_most(1.0f + 1.0f / 4096), 1.0f);
    EXPECT_EQ(half_at_most(1.0f + 3.0f / 4096), 1.0f);
    EXPECT_EQ(half_at_most(1.0f + 1.0f / 1024 - 1e-6f), 1.0f);
    EXPECT_EQ(half_at_most(1.0f + 1.0f / 1024), 1.0f + 1.0f / 1024);
    EXPECT_EQ(half_at_most(-1.0f - 1.0f / 4096), -1.0f - 1.0f / 1024);
    EXPECT_LT(half_at_most(-1e-9f), 0.0f);  // below a negative tiny value: the smallest negative subnormal
    EXPECT_EQ(half_at_most(65504.0f), 65504.0f);
}

TEST_P(RoundTrip, SurfaceSamplesAreExactEvenWithHalf) {
    const RoundTripCase& c = GetParam();
    Volume volume = make_volume(c.width, c.height, c.slices);
    std::mt19937 rng(77);
    std::uniform_real_distribution<float> depth(0.0f, float(volume.shape.depth_texels));
    volume.surface_depth.resize(std::size_t(c.width) * std::size_t(c.height));
    for (std::size_t n = 0; n < volume.surface_depth.size(); ++n) volume.surface_depth[n] = n % 3 == 0 ? 0.0f : depth(rng);
    for (const bool half : {false, true}) {
        SCOPED_TRACE(half ? "half" : "float");
        const fs::path path = dir_ / ("surface" + c.extension);
        write_volume(volume, path, {.half = half});
        const Volume read = read_volume(path);
        EXPECT_EQ(read.surface_depth, volume.surface_depth);  // float even with --half
        ASSERT_EQ(read.grids.size(), volume.grids.size());    // the surface is not a variant
    }
    // A volume without the samples reads back without them.
    volume.surface_depth.clear();
    const fs::path path = dir_ / ("plain" + c.extension);
    write_volume(volume, path);
    EXPECT_TRUE(read_volume(path).surface_depth.empty());
}

// A horizon map of random tangents, with more azimuths than the EXR atlas has tiles (so that it
// takes two channels) unless `sectors` says otherwise.
HorizonMap make_horizon_map(const Volume& volume, int sectors = 0, unsigned seed = 5) {
    const AtlasLayout layout = atlas_layout(volume.shape.slices);
    if (sectors == 0) sectors = std::max(kMinHorizonSectors, layout.cols * layout.rows + 3);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> tangent(0.0f, 9.0f);
    std::vector<float> values(std::size_t(volume.shape.width) * std::size_t(volume.shape.height) * std::size_t(sectors));
    for (std::size_t n = 0; n < values.size(); ++n) values[n] = n % 4 == 0 ? 0.0f : tangent(rng);
    return HorizonMap(volume.shape.width, volume.shape.height, sectors, 0.0349, volume.wrap, std::move(values));
}

TEST_P(RoundTrip, TheHorizonMapIsExactEvenWithHalfAndIsNotAGrid) {
    const RoundTripCase& c = GetParam();
    for (const int sectors : {0, kMinHorizonSectors}) {
        Volume volume = make_volume(c.width, c.height, c.slices);
        volume.horizon = make_horizon_map(volume, sectors);
        for (const bool half : {false, true}) {
            SCOPED_TRACE(std::to_string(volume.horizon->sectors()) + (half ? " sectors, half" : " sectors, float"));
            const fs::path path = dir_ / ("horizon" + c.extension);
            write_volume(volume, path, {.half = half});
            const Volume read = read_volume(path);
            ASSERT_TRUE(read.horizon.has_value());
            EXPECT_EQ(read.horizon->sectors(), volume.horizon->sectors());
            EXPECT_NEAR(read.horizon->min_elevation(), volume.horizon->min_elevation(), 1e-15);
            EXPECT_EQ(read.horizon->wrap(), volume.wrap);
            EXPECT_EQ(read.horizon->values(), volume.horizon->values());
            EXPECT_EQ(read.grids.size(), volume.grids.size());
        }
    }
    const Volume plain = make_volume(c.width, c.height, c.slices);
    const fs::path path = dir_ / ("plain" + c.extension);
    write_volume(plain, path);
    EXPECT_FALSE(read_volume(path).horizon.has_value());
}

TEST_P(RoundTrip, GridOrderIsKept) {
    const RoundTripCase& c = GetParam();
    // Neither sorted nor reverse sorted, so neither EXR's channel order nor OpenVDB's name order passes.
    const Volume volume = make_volume(c.width, c.height, c.slices, {"refined", "alpha", "donnelly"});
    const fs::path path = dir_ / ("volume" + c.extension);
    write_volume(volume, path);
    expect_same_volume(read_volume(path), volume);
}

TEST_P(RoundTrip, RepeatWrapEmptySourceAndNoParameters) {
    const RoundTripCase& c = GetParam();
    Volume volume = make_volume(c.width, c.height, c.slices, {"donnelly"});
    volume.wrap = WrapMode::Repeat;
    volume.source.clear();
    volume.bake.clear();
    volume.grids[0].parameters.clear();
    std::ranges::fill(volume.grids[0].values, 0.0f);  // an all-background VDB grid has no active voxels
    const fs::path path = dir_ / ("volume" + c.extension);
    write_volume(volume, path);
    expect_same_volume(read_volume(path), volume);
}

TEST_P(RoundTrip, OverwritesAnExistingFile) {
    const RoundTripCase& c = GetParam();
    const fs::path path = dir_ / ("volume" + c.extension);
    write_volume(make_volume(2, 2, 2), path);
    const Volume volume = make_volume(c.width, c.height, c.slices);
    write_volume(volume, path);
    expect_same_volume(read_volume(path), volume);
}

INSTANTIATE_TEST_SUITE_P(Shapes, RoundTrip,
                         ::testing::Values(RoundTripCase{".vdb", 5, 3, 7}, RoundTripCase{".vdb", 1, 1, 1},
                                           RoundTripCase{".vdb", 1, 4, 2}, RoundTripCase{".vdb", 19, 11, 16},
                                           RoundTripCase{".exr", 5, 3, 7}, RoundTripCase{".exr", 1, 1, 1},
                                           RoundTripCase{".exr", 1, 4, 2}, RoundTripCase{".exr", 19, 11, 16},
                                           RoundTripCase{".exr", 4, 2, 10}),
                         [](const auto& info) {
                             const RoundTripCase& c = info.param;
                             return c.extension.substr(1) + "_" + std::to_string(c.width) + "x" +
                                    std::to_string(c.height) + "x" + std::to_string(c.slices);
                         });

// --- temporaries ---

using test::dead_pid;

TEST_F(VolumeIo, AWriteRemovesTemporariesDeadWritersLeftAndNoOthers) {
    const fs::path target = dir_ / "out.vdb";
    const std::string dead = ".out.vdb.tmp-" + std::to_string(dead_pid()) + "-0";
    const std::string live = ".out.vdb.tmp-" + std::to_string(::getppid()) + "-3";  // our parent runs
    const std::string other_target = ".other.vdb.tmp-" + std::to_string(dead_pid()) + "-0";
    const std::string not_a_temporary = ".out.vdb.tmp-12ab-0";
    for (const std::string& name : {dead, live, other_target, not_a_temporary}) test::write_bytes(dir_ / name, "left");
    write_volume(make_volume(3, 2, 2), target);
    const std::vector<std::string> left = directory_entries();
    EXPECT_EQ(std::count(left.begin(), left.end(), dead), 0);
    for (const std::string& kept : {live, other_target, not_a_temporary, std::string("out.vdb")})
        EXPECT_EQ(std::count(left.begin(), left.end(), kept), 1) << kept;
}

// A render and its heat map: a failure writing the second leaves the first target as it was.
TEST_F(VolumeIo, FilesWrittenTogetherAreAllReplacedOrNoneIs) {
    test::write_bytes(dir_ / "a.bin", "old a");
    test::write_bytes(dir_ / "b.bin", "old b");
    const auto write_text = [](const std::string& text) { return [text](std::ofstream& out) { out << text; }; };
    EXPECT_THROW(write_files_atomically({{dir_ / "a.bin", write_text("new a")},
                                         {dir_ / "b.bin", [](std::ofstream&) { throw std::runtime_error("disk full"); }}}),
                 Error);
    EXPECT_EQ(test::read_bytes(dir_ / "a.bin"), "old a");
    EXPECT_EQ(test::read_bytes(dir_ / "b.bin"), "old b");
    EXPECT_THROW(write_files_atomically({{dir_ / "a.bin", write_text("new a")}, {dir_ / "no" / "b.bin", write_text("b")}}),
                 Error);
    EXPECT_EQ(test::read_bytes(dir_ / "a.bin"), "old a");
    EXPECT_EQ(directory_entries(), (std::vector<std::string>{"a.bin", "b.bin"}));  // no temporary left
    write_files_atomically({{dir_ / "a.bin", write_text("new a")}, {dir_ / "b.bin", write_text("new b")}});
    EXPECT_EQ(test::read_bytes(dir_ / "a.bin"), "new a");
    EXPECT_EQ(test::read_bytes(dir_ / "b.bin"), "new b");
}

TEST_F(VolumeIo, AWriteThroughASymbolicLinkReplacesTheFileItNamesAndKeepsTheLink) {
    fs::create_directory(dir_ / "real");
    test::write_bytes(dir_ / "real" / "volume.vdb", "old");
    fs::create_symlink("real/volume.vdb", dir_ / "link.vdb");
    const Volume volume = make_volume(3, 2, 2);
    write_volume(volume, dir_ / "link.vdb");
    EXPECT_TRUE(fs::is_symlink(dir_ / "link.vdb"));
    EXPECT_EQ(fs::read_symlink(dir_ / "link.vdb"), "real/volume.vdb");
    expect_same_volume(read_volume(dir_ / "real" / "volume.vdb"), volume);
    EXPECT_EQ(directory_entries(), (std::vector<std::string>{"link.vdb", "real"}));  // no temporary left
}

TEST_F(VolumeIo, ADanglingSymbolicLinkIsRefusedAndNothingIsCreated) {
    fs::create_symlink("nowhere/volume.vdb", dir_ / "link.vdb");
    const std::string message = write_error(make_volume(3, 2, 2), dir_ / "link.vdb");
    EXPECT_NE(message.find("symbolic link"), std::string::npos) << message;
    EXPECT_EQ(directory_entries(), std::vector<std::string>{"link.vdb"});
    EXPECT_FALSE(fs::exists(dir_ / "nowhere"));
}

TEST_F(VolumeIo, ATerminationSignalDuringAWriteRemovesItsTemporary) {
    const fs::path target = dir_ / "out.vdb";
    test::write_bytes(target, "old");
    for (const int signal : {SIGTERM, SIGINT, SIGHUP}) {
        SCOPED_TRACE(signal);
        EXPECT_EXIT(
            {
                remove_temporaries_on_termination_signals();
                write_file_atomically(target, [signal](std::ofstream& out) {
                    out << "partial";
                    out.flush();
                    std::raise(signal);
                });
            },
            ::testing::KilledBySignal(signal), "");
        EXPECT_EQ(directory_entries(), std::vector<std::string>{"out.vdb"});  // no temporary left
        EXPECT_EQ(test::read_bytes(target), "old");                           // the old file stays
    }
}

TEST_F(VolumeIo, UpperCaseExtensionsWork) {
    const Volume volume = make_volume(3, 2, 2);
    for (const char* name : {"a.VDB", "b.Exr"}) {
        write_volume(volume, dir_ / name);
        expect_same_volume(read_volume(dir_ / name), volume);
    }
}

TEST_F(VolumeIo, HalfRejectsValuesBeyondHalfRange) {
    Volume volume = make_volume(2, 2, 2);
    volume.grids[1].values[5] = 1.0e6f;
    for (const char* name : {"a.vdb", "a.exr"}) {
        const std::string message = write_error(volume, dir_ / name, {.half = true});
        EXPECT_NE(message.find("16-bit"), std::string::npos) << message;
        EXPECT_NO_THROW(write_volume(volume, dir_ / name));  // fine as 32-bit floats
    }
}

// --- the file layouts, seen through the plain libraries ---

TEST_F(VolumeIo, VdbLayoutMatchesTheSpecification) {
    const Volume volume = make_volume(5, 3, 7);
    const fs::path path = dir_ / "v.vdb";
    write_volume(volume, path, {.half = true});
    openvdb::initialize();
    openvdb::io::File file(path.string());
    file.open(false);
    EXPECT_EQ(file.getMetadata()->metaValue<std::string>("creator"), "reliefdf");
    const openvdb::GridPtrVecPtr grids = file.getGrids();
    ASSERT_EQ(grids->size(), 2u);
    const double dz = volume.shape.depth_texels / volume.shape.slices;
    for (const auto& base : *grids) {
        const auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
        ASSERT_TRUE(grid);
        EXPECT_EQ(grid->metaValue<std::int64_t>("reliefdf_format_version"), kFormatVersion);
        EXPECT_EQ(grid->metaValue<std::string>("variant"), grid->getName());
        EXPECT_EQ(grid->metaValue<std::int64_t>("width"), 5);
        EXPECT_EQ(grid->metaValue<std::int64_t>("height"), 3);
        EXPECT_EQ(grid->metaValue<std::int64_t>("slices"), 7);
        EXPECT_EQ(grid->metaValue<double>("depth_texels"), volume.shape.depth_texels);
        EXPECT_EQ(grid->metaValue<std::string>("wrap"), "clamp");
        EXPECT_EQ(grid->metaValue<std::string>("source"), volume.source);
        EXPECT_EQ(grid->metaValue<std::string>("bake:channel"), "luminance");
        EXPECT_EQ(grid->metaValue<double>("bake:gamma"), 2.2);
        EXPECT_EQ(grid->metaValue<std::int64_t>("param:lateral_subdivision"), 4);
        EXPECT_TRUE(grid->saveFloatAsHalf());
        EXPECT_EQ(grid->background(), 0.0f);
        const openvdb::Vec3d centre = grid->transform().indexToWorld(openvdb::Vec3d(2, 1, 3));
        EXPECT_NEAR(centre.x(), 2.5, 1e-12);
        EXPECT_NEAR(centre.y(), 1.5, 1e-12);
        EXPECT_NEAR(centre.z(), 3.5 * dz, 1e-12);
        const Grid* source = volume.find(grid->getName());
        ASSERT_NE(source, nullptr);
        // Index (i, j, k) is voxel (i, j, k).
        EXPECT_EQ(grid->tree().getValue(openvdb::Coord(4, 2, 6)), half_at_most(volume.at(*source, 4, 2, 6)));
    }
}

TEST_F(VolumeIo, ExrLayoutMatchesTheSpecification) {
    const Volume volume = make_volume(5, 3, 7);  // 7 slices: a 3 x 3 atlas with two unused tiles
    const fs::path path = dir_ / "v.exr";
    write_volume(volume, path);
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    EXPECT_EQ(header.compression(), Imf::ZIP_COMPRESSION);
    EXPECT_EQ(header.dataWindow().min, Imath::V2i(0, 0));
    EXPECT_EQ(header.dataWindow().max, Imath::V2i(15 - 1, 9 - 1));
    EXPECT_EQ(header.typedAttribute<Imf::IntAttribute>("reliefdf:atlas_cols").value(), 3);
    EXPECT_EQ(header.typedAttribute<Imf::IntAttribute>("reliefdf:atlas_rows").value(), 3);
    EXPECT_EQ(header.typedAttribute<Imf::StringAttribute>("reliefdf:variants").value(), "donnelly,refined");
    EXPECT_EQ(header.typedAttribute<Imf::StringAttribute>("reliefdf:donnelly:method").value(), "lower_envelope_bound");
    EXPECT_EQ(header.typedAttribute<Imf::IntAttribute>("reliefdf:bake:invert").value(), 1);
    EXPECT_EQ(header.typedAttribute<Imf::DoubleAttribute>("reliefdf:refined:epsilon").value(), 1e-3);
    ASSERT_NE(header.channels().findChannel("refined"), nullptr);
    EXPECT_EQ(header.channels().findChannel("refined")->type, Imf::FLOAT);

    std::vector<float> pixels(15 * 9, -1.0f);
    Imf::FrameBuffer frame;
    frame.insert("refined", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels.data()), sizeof(float),
                                       15 * sizeof(float)));
    file.setFrameBuffer(frame);
    file.readPixels(0, 8);
    const Grid& refined = *volume.find("refined");
    for (int k = 0; k < 7; ++k)
        for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 5; ++i)
                ASSERT_EQ(pixels[std::size_t((k / 3 * 3 + j) * 15 + k % 3 * 5 + i)], volume.at(refined, i, j, k))
                    << "slice " << k << " texel " << i << "," << j;
    for (int y = 6; y < 9; ++y)
        for (int x = 5; x < 15; ++x) EXPECT_EQ(pixels[std::size_t(y * 15 + x)], 0.0f) << "unused tile pixel " << x << "," << y;
}

TEST_F(VolumeIo, TheHorizonMapsLayoutMatchesTheSpecificationInBothFormats) {
    Volume volume = make_volume(5, 3, 7);           // a 3 x 3 atlas: 9 tiles per channel
    volume.horizon = make_horizon_map(volume, 12);  // two channels, the second with 3 azimuths
    const HorizonMap& horizon = *volume.horizon;
    const fs::path vdb = dir_ / "h.vdb", exr = dir_ / "h.exr";
    write_volume(volume, vdb, {.half = true});
    write_volume(volume, exr, {.half = true});

    openvdb::initialize();
    openvdb::io::File file(vdb.string());
    file.open(false);
    const auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("horizon"));
    ASSERT_TRUE(grid);
    EXPECT_FALSE(grid->saveFloatAsHalf());
    EXPECT_EQ(grid->metaValue<std::int64_t>("param:sectors"), 12);
    EXPECT_NEAR(grid->metaValue<double>("param:min_elevation_deg"), 0.0349 * 180 / std::numbers::pi, 1e-12);
    EXPECT_EQ(grid->metaValue<std::int64_t>("slices"), 7);  // the volume's, like every grid's
    for (int s = 0; s < 12; ++s)
        for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 5; ++i)
                ASSERT_EQ(grid->tree().getValue(openvdb::Coord(i, j, s)), horizon.tan_horizon(i, j, s)) << i << "," << j << "," << s;

    Imf::InputFile input(exr.c_str());
    const Imf::Header& header = input.header();
    EXPECT_EQ(header.typedAttribute<Imf::IntAttribute>("reliefdf:horizon:sectors").value(), 12);
    for (const char* name : {"horizon.0", "horizon.1"}) {
        ASSERT_NE(header.channels().findChannel(name), nullptr) << name;
        EXPECT_EQ(header.channels().findChannel(name)->type, Imf::FLOAT);
    }
    EXPECT_EQ(header.channels().findChannel("horizon.2"), nullptr);
    std::vector<std::vector<float>> pixels(2, std::vector<float>(15 * 9, -1.0f));
    Imf::FrameBuffer frame;
    for (int c = 0; c < 2; ++c)
        frame.insert("horizon." + std::to_string(c), Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels[c].data()),
                                                                sizeof(float), 15 * sizeof(float)));
    input.setFrameBuffer(frame);
    input.readPixels(0, 8);
    for (int s = 0; s < 12; ++s) {
        const int c = s / 9, tile = s % 9;
        for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 5; ++i)
                ASSERT_EQ(pixels[c][std::size_t((tile / 3 * 3 + j) * 15 + tile % 3 * 5 + i)], horizon.tan_horizon(i, j, s))
                    << "azimuth " << s << " texel " << i << "," << j;
    }
    for (int y = 3; y < 9; ++y)  // channel 1 uses tiles 0-2 (the first row) only
        for (int x = 0; x < 15; ++x) EXPECT_EQ(pixels[1][std::size_t(y * 15 + x)], 0.0f) << "unused tile pixel " << x << "," << y;
}

TEST_F(VolumeIo, ExrHalfChannelsAreHalf) {
    const fs::path path = dir_ / "v.exr";
    write_volume(make_volume(2, 2, 3), path, {.half = true});
    Imf::InputFile file(path.c_str());
    for (const char* name : {"donnelly", "refined"}) {
        ASSERT_NE(file.header().channels().findChannel(name), nullptr);
        EXPECT_EQ(file.header().channels().findChannel(name)->type, Imf::HALF);
    }
}

// A reliefdf EXR written with plain OpenEXR, from the specification: 2 x 2 texels, 3 slices (2 x 2 atlas),
// one variant. The attribute `omit` is left out, then `edit` may break the header further. (Omitting
// rather than Header::erase: erase leaks the attribute in OpenEXR 3.1.)
void write_plain_exr(const fs::path& path, const std::string& omit = "",
                     const std::function<void(Imf::Header&)>& edit = {}) {
    Imf::Header header(4, 4);
    header.compression() = Imf::ZIP_COMPRESSION;
    header.channels().insert("donnelly", Imf::Channel(Imf::FLOAT));
    const auto insert = [&](const char* name, const Imf::Attribute& attribute) {
        if (name != omit) header.insert(name, attribute);
    };
    insert("reliefdf:format_version", Imf::IntAttribute(1));
    insert("reliefdf:width", Imf::IntAttribute(2));
    insert("reliefdf:height", Imf::IntAttribute(2));
    insert("reliefdf:slices", Imf::IntAttribute(3));
    insert("reliefdf:atlas_cols", Imf::IntAttribute(2));
    insert("reliefdf:atlas_rows", Imf::IntAttribute(2));
    insert("reliefdf:depth_texels", Imf::DoubleAttribute(1.5));
    insert("reliefdf:wrap", Imf::StringAttribute("repeat"));
    insert("reliefdf:source", Imf::StringAttribute("h.png"));
    insert("reliefdf:variants", Imf::StringAttribute("donnelly"));
    insert("reliefdf:donnelly:lateral_subdivision", Imf::IntAttribute(2));
    if (edit) edit(header);
    std::vector<float> pixels(16);
    for (std::size_t n = 0; n < pixels.size(); ++n) pixels[n] = float(n);
    Imf::OutputFile file(path.c_str(), header);
    Imf::FrameBuffer frame;
    frame.insert("donnelly", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels.data()), sizeof(float),
                                        4 * sizeof(float)));
    file.setFrameBuffer(frame);
    file.writePixels(4);
}

TEST_F(VolumeIo, ReadsAnExrWrittenFromTheSpecification) {
    const fs::path path = dir_ / "plain.exr";
    write_plain_exr(path);
    const Volume volume = read_volume(path);
    EXPECT_EQ(volume.shape, (VolumeShape{2, 2, 3, 1.5}));
    EXPECT_EQ(volume.wrap, WrapMode::Repeat);
    EXPECT_EQ(volume.source, "h.png");
    ASSERT_EQ(volume.grids.size(), 1u);
    EXPECT_EQ(volume.grids[0].parameters, (Parameters{{"lateral_subdivision", std::int64_t(2)}}));
    // Pixel (x, y) holds y * 4 + x; slice 2 is the tile at column 0, row 1.
    EXPECT_EQ(volume.at(volume.grids[0], 1, 0, 0), 1.0f);
    EXPECT_EQ(volume.at(volume.grids[0], 0, 1, 1), 6.0f);
    EXPECT_EQ(volume.at(volume.grids[0], 1, 1, 2), 13.0f);
}

// --- formats, layout, dispatch ---

TEST(VolumeFormatFromPath, IsCaseInsensitiveAndStrict) {
    EXPECT_EQ(volume_format_from_path("a/b.vdb"), VolumeFormat::Vdb);
    EXPECT_EQ(volume_format_from_path("B.VdB"), VolumeFormat::Vdb);
    EXPECT_EQ(volume_format_from_path("x.exr"), VolumeFormat::Exr);
    EXPECT_EQ(volume_format_from_path("x.EXR"), VolumeFormat::Exr);
    EXPECT_EQ(volume_format_from_path("x.ktx2"), VolumeFormat::Ktx2);
    EXPECT_EQ(volume_format_from_path("x.KTX2"), VolumeFormat::Ktx2);
    EXPECT_EQ(volume_format_from_path("x.ktx"), std::nullopt);  // KTX 1 is another format
    EXPECT_EQ(volume_format_from_path("x.png"), std::nullopt);
    EXPECT_EQ(volume_format_from_path("vdb"), std::nullopt);
    EXPECT_EQ(volume_format_from_path("x.vdb.tmp"), std::nullopt);
    EXPECT_EQ(volume_format_from_path("dir.vdb/x"), std::nullopt);
}

TEST(AtlasLayout, IsTheSmallestSquarishGrid) {
    EXPECT_EQ(atlas_layout(1).cols, 1);
    EXPECT_EQ(atlas_layout(1).rows, 1);
    EXPECT_EQ(atlas_layout(7).cols, 3);
    EXPECT_EQ(atlas_layout(7).rows, 3);
    EXPECT_EQ(atlas_layout(10).cols, 4);
    EXPECT_EQ(atlas_layout(10).rows, 3);
    const auto check = [](int slices) {
        const AtlasLayout layout = atlas_layout(slices);
        const std::int64_t cols = layout.cols, rows = layout.rows;
        ASSERT_GE(cols * cols, slices) << slices;
        ASSERT_LT((cols - 1) * (cols - 1), slices) << slices;
        ASSERT_GE(cols * rows, slices) << slices;
        ASSERT_LT(cols * (rows - 1), slices) << slices;
    };
    for (int slices = 1; slices <= 5000; ++slices) check(slices);
    // Around large perfect squares a double sqrt can round either way.
    for (const int root : {46339, 46340}) {
        const int square = root * root;
        for (int slices : {square - 1, square, square + 1}) check(slices);
    }
    check(std::numeric_limits<int>::max());
    EXPECT_THROW(atlas_layout(0), Error);
}

TEST_F(VolumeIo, UnknownExtensionIsRejected) {
    const fs::path path = dir_ / "volume.png";
    EXPECT_EQ(write_error(make_volume(2, 2, 2), path),
              "unknown volume format '.png' for '" + path.string() + "' (use .vdb, .exr or .ktx2)");
    EXPECT_EQ(read_error(path), "unknown volume format '.png' for '" + path.string() + "' (use .vdb, .exr or .ktx2)");
    EXPECT_TRUE(directory_entries().empty());
}

TEST_F(VolumeIo, MissingFileIsReported) {
    for (const char* name : {"missing.vdb", "missing.exr"})
        EXPECT_EQ(read_error(dir_ / name), "cannot open '" + (dir_ / name).string() + "': no such file");
    EXPECT_EQ(read_error(dir_), "unknown volume format '' for '" + dir_.string() + "' (use .vdb, .exr or .ktx2)");
    fs::create_directory(dir_ / "d.vdb");
    expect_read_error(dir_ / "d.vdb", "is a directory");
}

// --- atomic writes ---

TEST_F(VolumeIo, MissingDirectoryThrowsAndCreatesNothing) {
    for (const char* name : {"x.vdb", "x.exr"}) {
        const fs::path path = dir_ / "missing" / name;
        EXPECT_EQ(write_error(make_volume(2, 2, 2), path), "cannot write '" + path.string() + "': No such file or directory");
        EXPECT_FALSE(fs::exists(dir_ / "missing"));
    }
    EXPECT_TRUE(directory_entries().empty());
}

TEST_F(VolumeIo, ParentThatIsAFileThrows) {
    write_bytes(dir_ / "file", "x");
    const fs::path path = dir_ / "file" / "x.vdb";
    EXPECT_EQ(write_error(make_volume(2, 2, 2), path), "cannot write '" + path.string() + "': Not a directory");
    EXPECT_EQ(directory_entries(), std::vector<std::string>{"file"});
}

TEST_F(VolumeIo, TargetThatIsADirectoryIsLeftAlone) {
    fs::create_directory(dir_ / "x.exr");
    const std::string message = write_error(make_volume(2, 2, 2), dir_ / "x.exr");
    EXPECT_NE(message.find("cannot write '" + (dir_ / "x.exr").string() + "'"), std::string::npos) << message;
    EXPECT_TRUE(fs::is_directory(dir_ / "x.exr"));
    EXPECT_EQ(directory_entries(), std::vector<std::string>{"x.exr"});
}

TEST_F(VolumeIo, InvalidVolumesAreRejectedBeforeAnythingIsWritten) {
    const fs::path path = dir_ / "x.vdb";
    Volume wrong_size = make_volume(3, 3, 3);
    wrong_size.grids[1].values.pop_back();
    EXPECT_NE(write_error(wrong_size, path).find("grid 'refined' has 26 values, expected 3 x 3 x 3 = 27"), std::string::npos);
    Volume nan = make_volume(3, 3, 3);
    nan.grids[0].values[nan.shape.index(1, 2, 0)] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_NE(write_error(nan, path).find("non-finite value nan at voxel (1, 2, 0)"), std::string::npos);
    Volume duplicate = make_volume(3, 3, 3, {"donnelly", "donnelly"});
    EXPECT_NE(write_error(duplicate, path).find("two grids are named 'donnelly'"), std::string::npos);
    Volume bad_name = make_volume(3, 3, 3, {"a,b"});
    EXPECT_NE(write_error(bad_name, path).find("grid 'a,b'"), std::string::npos);
    Volume no_grids = make_volume(3, 3, 3, {});
    EXPECT_NE(write_error(no_grids, path).find("no grids"), std::string::npos);
    Volume flat = make_volume(3, 3, 3);
    flat.shape.depth_texels = 0;
    EXPECT_NE(write_error(flat, path).find("depth_texels 0"), std::string::npos);
    EXPECT_TRUE(directory_entries().empty());
}

TEST_F(VolumeIo, FailedWriteLeavesExistingTargetUntouched) {
    const fs::path path = dir_ / "x.exr";
    write_volume(make_volume(3, 2, 2), path);
    const std::string before = read_bytes(path);
    // Only the EXR writer knows int parameters must fit 32 bits, so this fails with the temporary open.
    Volume volume = make_volume(4, 4, 4);
    volume.grids[0].parameters["huge"] = std::int64_t(1) << 40;
    const std::string message = write_error(volume, path);
    EXPECT_NE(message.find("cannot write '" + path.string() + "': parameter 'reliefdf:donnelly:huge'"), std::string::npos)
        << message;
    EXPECT_EQ(read_bytes(path), before);
    EXPECT_EQ(directory_entries(), std::vector<std::string>{"x.exr"});
}

// A write error in the middle of the file (here: the file size limit, standing in for a full disk) must be
// noticed even where the library does not check its stream.
class FileSizeLimit {
public:
    explicit FileSizeLimit(rlim_t bytes) {
        previous_signal_ = std::signal(SIGXFSZ, SIG_IGN);  // get EFBIG instead of being killed
        ::getrlimit(RLIMIT_FSIZE, &previous_);
        rlimit limited = previous_;
        limited.rlim_cur = bytes;
        ::setrlimit(RLIMIT_FSIZE, &limited);
    }
    FileSizeLimit(const FileSizeLimit&) = delete;
    FileSizeLimit& operator=(const FileSizeLimit&) = delete;
    ~FileSizeLimit() {
        ::setrlimit(RLIMIT_FSIZE, &previous_);
        std::signal(SIGXFSZ, previous_signal_);
    }

private:
    rlimit previous_{};
    void (*previous_signal_)(int) = nullptr;
};

TEST_F(VolumeIo, WriteErrorsAreDetectedAndCleanedUp) {
    for (const char* name : {"x.vdb", "x.exr"}) {
        SCOPED_TRACE(name);
        const fs::path path = dir_ / name;
        write_volume(make_volume(2, 2, 2), path);
        const std::string before = read_bytes(path);
        const Volume big = make_volume(32, 32, 16);  // random floats compress poorly: far over the limit
        std::string message;
        {
            const FileSizeLimit limit(16 * 1024);
            message = write_error(big, path);
        }
        EXPECT_NE(message.find("cannot write '" + path.string() + "'"), std::string::npos) << message;
        EXPECT_NE(message.find("File too large"), std::string::npos) << message;
        EXPECT_EQ(message.find('\n'), std::string::npos) << message;
        EXPECT_EQ(read_bytes(path), before);
        EXPECT_EQ(directory_entries(), std::vector<std::string>{name});
        fs::remove(path);
    }
}

// --- malformed input ---

TEST_F(VolumeIo, TruncatedFilesAreRejected) {
    for (const char* name : {"x.vdb", "x.exr"}) {
        const fs::path path = dir_ / name;
        write_volume(make_volume(9, 7, 5), path);
        const std::string bytes = read_bytes(path);
        for (const std::size_t keep : {std::size_t(0), std::size_t(10), bytes.size() / 3, bytes.size() / 2, bytes.size() - 1}) {
            SCOPED_TRACE(std::string(name) + " truncated to " + std::to_string(keep) + " bytes");
            write_bytes(path, bytes.substr(0, keep));
            expect_read_error(path, "");
        }
    }
}

TEST_F(VolumeIo, GarbageIsRejected) {
    std::mt19937 rng(7);
    std::string garbage(4096, '\0');
    for (char& c : garbage) c = static_cast<char>(rng());
    write_bytes(dir_ / "x.vdb", garbage);
    expect_read_error(dir_ / "x.vdb", "has no reliefdf integrity trailer");
    expect_read_error(dir_ / "x.vdb", "is not a readable VDB file", {.allow_unverified_vdb = true});
    write_bytes(dir_ / "x.exr", garbage);
    expect_read_error(dir_ / "x.exr", "is not a readable EXR file");
    // Each format's magic number in the other's extension.
    write_volume(make_volume(2, 2, 2), dir_ / "real.exr");
    fs::copy_file(dir_ / "real.exr", dir_ / "fake.vdb");
    expect_read_error(dir_ / "fake.vdb", "is not a readable VDB file", {.allow_unverified_vdb = true});
    write_volume(make_volume(2, 2, 2), dir_ / "real.vdb");
    fs::copy_file(dir_ / "real.vdb", dir_ / "fake.exr");
    expect_read_error(dir_ / "fake.exr", "is not a readable EXR file");
}

// OpenEXR allocates an attribute's declared size before reading it (1.7 GB for a fuzzed 2.5 KB file):
// sizes that run past the end of the file, or that disagree with what the reader consumes, are refused
// before OpenEXR opens it (exr_file_check.h).
TEST_F(VolumeIo, AnExrAttributeClaimingMoreBytesThanTheFileHoldsIsRefusedBeforeOpenExrReadsIt) {
    const fs::path path = dir_ / "v.exr";
    write_volume(make_volume(4, 3, 2), path);
    std::string bytes = read_bytes(path);
    // "reliefdf:source\0string\0" then the int32 size: claim 1.7 GB.
    const std::string key = std::string("reliefdf:source") + '\0' + "string" + '\0';
    const std::size_t at = bytes.find(key);
    ASSERT_NE(at, std::string::npos);
    const std::uint32_t claimed = 1702129152;
    for (int b = 0; b < 4; ++b) bytes[at + key.size() + std::size_t(b)] = static_cast<char>(claimed >> (8 * b));
    write_bytes(path, bytes);
    expect_read_error(path, "attribute 'reliefdf:source' (string) declares 1702129152 bytes, and ");
    // A negative size too.
    for (int b = 0; b < 4; ++b) bytes[at + key.size() + std::size_t(b)] = '\xff';
    write_bytes(path, bytes);
    expect_read_error(path, "attribute 'reliefdf:source' has no valid size");
    // A fixed-size attribute whose declared size differs from its type's, and a channel list whose
    // channels run past its declared size: OpenEXR's C++ reader and OpenEXRCore would each read another
    // header from there.
    write_volume(make_volume(4, 3, 2), path);
    bytes = read_bytes(path);
    const std::string window = std::string("dataWindow") + '\0' + "box2i" + '\0';
    bytes[bytes.find(window) + window.size()] = 17;
    write_bytes(path, bytes);
    expect_read_error(path, "attribute 'dataWindow' (box2i) has size 17, its type has 16");
    write_volume(make_volume(4, 3, 2), path);
    bytes = read_bytes(path);
    const std::string channels = std::string("channels") + '\0' + "chlist" + '\0';
    --bytes[bytes.find(channels) + channels.size()];
    write_bytes(path, bytes);
    expect_read_error(path, "attribute 'channels' (chlist) holds ");
    // A name without its NUL.
    write_bytes(path, bytes.substr(0, 8) + std::string(300, 'a'));
    expect_read_error(path, "without its NUL");
}

// Writes a small volume to `path` with `inserted` spliced into its header right after the
// dataWindow attribute (its name, type name, size and 16 bytes of box2i).
void write_volume_inserting_after_data_window(const fs::path& path, const std::string& inserted) {
    write_volume(make_volume(4, 3, 2), path);
    std::string bytes = read_bytes(path);
    const std::string window = std::string("dataWindow") + '\0' + "box2i" + '\0';
    const std::size_t at = bytes.find(window);
    ASSERT_NE(at, std::string::npos);
    bytes.insert(at + window.size() + 4 + 16, inserted);
    write_bytes(path, bytes);
}

// OpenEXRCore and the C++ reader disagree on which of two same-named attributes counts: a second
// dataWindow of 12255264 x 7937 behind a valid 32 x 32 one made the C++ reader allocate 1.5 GB for
// a 2.8 KB file (tests/fuzz/corpus/read_exr/second-data-window-claims-12-million-columns.exr).
TEST_F(VolumeIo, AnExrHeaderNamingOneAttributeTwiceIsRefusedBeforeOpenExrReadsIt) {
    const fs::path path = dir_ / "v.exr";
    std::string second = std::string("dataWindow") + '\0' + "box2i" + '\0';
    for (const std::int32_t v : {16, 0, 0, 12255263, 7936})
        for (int b = 0; b < 4; ++b) second += static_cast<char>(std::uint32_t(v) >> (8 * b));
    write_volume_inserting_after_data_window(path, second);
    expect_read_error(path, "header 0 has two attributes named 'dataWindow'");
}

// An attribute with an empty type name: OpenEXRCore reports it and still returns success from
// exr_start_read, with default attributes in place of the rest of the header, so the check refuses
// it in its own walk and on any error Core reports
// (tests/fuzz/corpus/read_exr/empty-type-name-then-data-window-of-12-million-columns.exr).
TEST_F(VolumeIo, AnExrAttributeWithAnEmptyTypeNameIsRefusedBeforeOpenExrReadsIt) {
    const fs::path path = dir_ / "v.exr";
    write_volume_inserting_after_data_window(path, std::string("di") + '\0' + '\0' + std::string("\x02\0\0\0re", 6));
    expect_read_error(path, "attribute 'di' has an empty type name");
}

TEST_F(VolumeIo, ExrHeaderProblemsAreNamed) {
    struct Case {
        const char* what;
        std::string omit;
        std::function<void(Imf::Header&)> edit;
        const char* fragment;
    };
    const std::vector<Case> cases = {
        {"missing attribute", "reliefdf:depth_texels", {}, "attribute 'reliefdf:depth_texels' is missing"},
        {"absurd depth", "", [](Imf::Header& h) { h.insert("reliefdf:depth_texels", Imf::DoubleAttribute(1e308)); },
         "depth_texels 1e+308 must be positive and at most 1e+06"},
        {"missing variants", "reliefdf:variants", {}, "attribute 'reliefdf:variants' is missing"},
        {"missing version", "reliefdf:format_version", {}, "attribute 'reliefdf:format_version' is missing"},
        {"wrong type", "reliefdf:width", [](Imf::Header& h) { h.insert("reliefdf:width", Imf::FloatAttribute(2.0f)); },
         "attribute 'reliefdf:width' has type float, expected int"},
        {"format version", "", [](Imf::Header& h) { h.insert("reliefdf:format_version", Imf::IntAttribute(3)); },
         "format version 3"},
        {"format version 0", "", [](Imf::Header& h) { h.insert("reliefdf:format_version", Imf::IntAttribute(0)); },
         "format version 0"},
        {"surface flag without channel", "", [](Imf::Header& h) { h.insert("reliefdf:surface", Imf::IntAttribute(1)); },
         "the surface has no channel"},
        {"surface channel half", "", [](Imf::Header& h) {
             h.insert("reliefdf:surface", Imf::IntAttribute(1));
             h.channels().insert("surface", Imf::Channel(Imf::HALF));
         },
         "channel 'surface' is not FLOAT"},
        {"surface as a variant", "", [](Imf::Header& h) {
             h.channels().insert("surface", Imf::Channel(Imf::FLOAT));
             h.insert("reliefdf:variants", Imf::StringAttribute("donnelly,surface"));
         },
         "reserved name 'surface'"},
        {"atlas layout", "", [](Imf::Header& h) { h.insert("reliefdf:atlas_cols", Imf::IntAttribute(3)); }, "atlas layout 3 x 2"},
        {"dimensions vs window", "", [](Imf::Header& h) { h.insert("reliefdf:width", Imf::IntAttribute(1)); }, "data window"},
        {"zero slices", "", [](Imf::Header& h) { h.insert("reliefdf:slices", Imf::IntAttribute(0)); }, "'reliefdf:slices' is 0"},
        {"voxel limit", "", [](Imf::Header& h) { h.insert("reliefdf:slices", Imf::IntAttribute(std::numeric_limits<int>::max())); }, "exceed the limit"},
        {"wrap", "", [](Imf::Header& h) { h.insert("reliefdf:wrap", Imf::StringAttribute("mirror")); }, "'mirror'"},
        {"depth", "", [](Imf::Header& h) { h.insert("reliefdf:depth_texels", Imf::DoubleAttribute(-1)); }, "depth_texels -1"},
        {"channel missing", "", [](Imf::Header& h) { h.insert("reliefdf:variants", Imf::StringAttribute("donnelly,refined")); }, "variant 'refined' has no channel"},
        {"uint channel", "", [](Imf::Header& h) {
             h.channels().insert("refined", Imf::Channel(Imf::UINT));
             h.insert("reliefdf:variants", Imf::StringAttribute("donnelly,refined"));
         },
         "channel 'refined' holds unsigned ints"},
        {"duplicate variant", "", [](Imf::Header& h) { h.insert("reliefdf:variants", Imf::StringAttribute("donnelly,donnelly")); }, "lists 'donnelly' twice"},
        {"parameter type", "", [](Imf::Header& h) { h.insert("reliefdf:bake:x", Imf::FloatAttribute(1)); }, "attribute 'reliefdf:bake:x' has type float"},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.what);
        const fs::path path = dir_ / "bad.exr";
        write_plain_exr(path, c.omit, c.edit);
        expect_read_error(path, c.fragment);
    }
}

TEST_F(VolumeIo, ExrNonFiniteValuesAreRejected) {
    const fs::path path = dir_ / "nan.exr";
    Imf::Header header(1, 1);
    header.channels().insert("donnelly", Imf::Channel(Imf::FLOAT));
    header.insert("reliefdf:format_version", Imf::IntAttribute(1));
    for (const char* name : {"reliefdf:width", "reliefdf:height", "reliefdf:slices", "reliefdf:atlas_cols", "reliefdf:atlas_rows"})
        header.insert(name, Imf::IntAttribute(1));
    header.insert("reliefdf:depth_texels", Imf::DoubleAttribute(1));
    header.insert("reliefdf:wrap", Imf::StringAttribute("clamp"));
    header.insert("reliefdf:source", Imf::StringAttribute(""));
    header.insert("reliefdf:variants", Imf::StringAttribute("donnelly"));
    float value = std::numeric_limits<float>::infinity();
    {
        Imf::OutputFile file(path.c_str(), header);
        Imf::FrameBuffer frame;
        frame.insert("donnelly", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(&value), sizeof(float), sizeof(float)));
        file.setFrameBuffer(frame);
        file.writePixels(1);
    }
    expect_read_error(path, "non-finite value inf at voxel (0, 0, 0)");
}

// The integrity trailer of docs/file-format.md, built from that text alone (not from the reader's
// code): it lets the tests craft files that pass verification and reach the checks behind it.
std::string trailer_per_specification(const std::string& payload, const VolumeShape& shape, std::uint32_t grids) {
    std::string fields;
    const auto put = [&](std::uint64_t value, int bytes) {
        for (int b = 0; b < bytes; ++b) fields.push_back(static_cast<char>(value >> (8 * b)));
    };
    put(1, 4);
    put(grids, 4);
    put(payload.size(), 8);
    put(std::uint32_t(shape.width), 4);
    put(std::uint32_t(shape.height), 4);
    put(std::uint32_t(shape.slices), 4);
    put(0, 4);
    put(std::bit_cast<std::uint64_t>(shape.depth_texels), 8);
    const std::string hashed = payload + fields;
    unsigned char digest[SHA256_DIGEST_LENGTH];
    SHA256(reinterpret_cast<const unsigned char*>(hashed.data()), hashed.size(), digest);
    return fields + std::string(reinterpret_cast<const char*>(digest), sizeof digest) + "RELIEFDF-TRAILER";
}

enum class Trailer { None,
                     Sealed };

// Reads the .vdb at `from`, lets `edit` change its grids, and writes them to `to` with plain OpenVDB.
// Sealed, a trailer for `from`'s shape and the edited grid count follows: a crafted file that passes
// verification. Without, the file is what other tools (and reliefdf before the trailer) write.
void rewrite_vdb(const fs::path& from, const fs::path& to, const std::function<void(openvdb::GridPtrVec&)>& edit,
                 Trailer trailer = Trailer::Sealed) {
    openvdb::initialize();
    const VolumeShape shape = read_volume(from).shape;
    openvdb::io::File in(from.string());
    in.open(false);
    openvdb::GridPtrVecPtr grids = in.getGrids();
    const openvdb::MetaMap::Ptr meta = in.getMetadata();
    in.close();
    edit(*grids);
    openvdb::io::File(to.string()).write(*grids, *meta);
    if (trailer == Trailer::Sealed) {
        const std::string payload = read_bytes(to);
        write_bytes(to, payload + trailer_per_specification(payload, shape, std::uint32_t(grids->size())));
    }
}

openvdb::FloatGrid& float_grid(openvdb::GridPtrVec& grids, std::size_t n) {
    return *openvdb::gridPtrCast<openvdb::FloatGrid>(grids.at(n));
}

// --- the .vdb integrity trailer ---

TEST_F(VolumeIo, EveryVdbEndsInTheTrailerTheSpecificationDescribes) {
    for (const bool surface : {false, true}) {
        Volume volume = make_volume(6, 5, 3);
        if (surface) volume.surface_depth.assign(30, 0.5f);
        const fs::path path = dir_ / "v.vdb";
        write_volume(volume, path);
        const std::string bytes = read_bytes(path);
        ASSERT_GT(bytes.size(), 88u);
        const std::string payload = bytes.substr(0, bytes.size() - 88);
        EXPECT_EQ(bytes.substr(payload.size()),
                  trailer_per_specification(payload, volume.shape, std::uint32_t(volume.grids.size() + surface)));
    }
}

// The file UUID of docs/file-format.md, built from that text alone: the version-8 UUID of the first 16
// bytes of the SHA-256 of the OpenVDB stream without the UUID's 36 characters (bytes 21 to 56).
std::string uuid_per_specification(const std::string& payload) {
    const std::string hashed = payload.substr(0, 21) + payload.substr(57);
    unsigned char digest[SHA256_DIGEST_LENGTH];
    SHA256(reinterpret_cast<const unsigned char*>(hashed.data()), hashed.size(), digest);
    digest[6] = static_cast<unsigned char>((digest[6] & 0x0f) | 0x80);
    digest[8] = static_cast<unsigned char>((digest[8] & 0x3f) | 0x80);
    std::string uuid;
    for (int n = 0; n < 16; ++n) {
        char hex[3];
        std::snprintf(hex, sizeof hex, "%02x", digest[n]);
        uuid += (n == 4 || n == 6 || n == 8 || n == 10 ? "-" : "") + std::string(hex);
    }
    return uuid;
}

TEST_F(VolumeIo, AVdbIsTheSameBytesOnEveryWriteWithTheUuidTheSpecificationDerivesWhichOpenVdbReads) {
    Volume volume = make_volume(6, 5, 3);
    volume.surface_depth.assign(30, 0.5f);
    const fs::path a = dir_ / "a.vdb", b = dir_ / "b.vdb";
    write_volume(volume, a, {.half = true});
    write_volume(volume, b, {.half = true});
    const std::string bytes = read_bytes(a);
    EXPECT_TRUE(bytes == read_bytes(b)) << "two writes of one volume differ";
    ASSERT_GT(bytes.size(), 88u + 57u);
    const std::string payload = bytes.substr(0, bytes.size() - 88);
    const std::string uuid = payload.substr(21, 36);
    EXPECT_EQ(uuid, uuid_per_specification(payload));
    // OpenVDB parses it as the file's UUID (boost::uuids' reader), with the grids after it.
    openvdb::initialize();
    openvdb::io::File file(a.string());
    file.open(false);
    EXPECT_EQ(file.getUniqueTag(), uuid);
    EXPECT_EQ(file.getGrids()->size(), 3u);
    file.close();
    // Another volume has another UUID.
    volume.surface_depth[7] = 0.25f;
    write_volume(volume, b, {.half = true});
    EXPECT_NE(read_bytes(b).substr(21, 36), uuid);
}

TEST_F(VolumeIo, AFileSealedPerTheSpecificationReadsBackIdentically) {
    const fs::path good = dir_ / "good.vdb";
    write_volume(make_volume(5, 3, 7), good);
    rewrite_vdb(good, dir_ / "sealed.vdb", [](openvdb::GridPtrVec&) {});
    expect_same_volume(read_volume(dir_ / "sealed.vdb"), read_volume(good));
}

TEST_F(VolumeIo, AVdbWithoutTheTrailerIsReadOnlyWhenUnverifiedReadsAreAllowed) {
    const fs::path good = dir_ / "good.vdb";
    write_volume(make_volume(5, 3, 7), good);
    const fs::path plain = dir_ / "plain.vdb";
    rewrite_vdb(
        good, plain, [](openvdb::GridPtrVec&) {}, Trailer::None);
    expect_read_error(plain, "has no reliefdf integrity trailer");
    expect_read_error(plain, "--unverified");
    expect_same_volume(read_volume(plain, {.allow_unverified_vdb = true}), read_volume(good));
    // reliefdf's own output before the trailer: the same OpenVDB stream without its last 88 bytes.
    const std::string bytes = read_bytes(good);
    write_bytes(plain, bytes.substr(0, bytes.size() - 88));
    expect_read_error(plain, "has no reliefdf integrity trailer");
    expect_same_volume(read_volume(plain, {.allow_unverified_vdb = true}), read_volume(good));
}

// A single flipped bit anywhere, payload or trailer, is refused before OpenVDB parses the file. Without
// the trailer, OpenVDB 10.0.1 crashes on some of these (heap overflow in bloscFromStream).
TEST_F(VolumeIo, EveryFlippedBitOfAVdbIsRefusedAsDamage) {
    Volume volume = make_volume(9, 7, 5);
    volume.surface_depth.assign(63, 0.5f);
    const fs::path good = dir_ / "good.vdb";
    write_volume(volume, good);
    const std::string bytes = read_bytes(good);
    const fs::path path = dir_ / "flipped.vdb";
    std::mt19937 rng(3);
    for (std::size_t at = 0; at < bytes.size(); at += at + 88 >= bytes.size() ? 1 : 1 + rng() % 7) {
        std::string flipped = bytes;
        flipped[at] = static_cast<char>(flipped[at] ^ (1 << (rng() % 8)));
        write_bytes(path, flipped);
        SCOPED_TRACE("byte " + std::to_string(at) + " of " + std::to_string(bytes.size()));
        expect_read_error(path, "is damaged: ");
    }
}

TEST_F(VolumeIo, MetadataThatDisagreesWithAValidTrailerIsRefused) {
    const fs::path good = dir_ / "good.vdb";
    write_volume(make_volume(5, 3, 7), good);
    const fs::path bad = dir_ / "bad.vdb";
    // Every grid claims 65536 rows; the trailer, sealed for the real shape, still says 3.
    rewrite_vdb(good, bad, [](auto& g) {
        for (auto& grid : g) grid->insertMeta("height", openvdb::Int64Metadata(65536));
    });
    expect_read_error(bad, "disagrees with its integrity trailer");
    // One grid left, sealed as the two the trailer of the original recorded.
    rewrite_vdb(
        good, bad, [](auto& g) { g.pop_back(); }, Trailer::None);
    const std::string payload = read_bytes(bad);
    write_bytes(bad, payload + trailer_per_specification(payload, read_volume(good).shape, 2));
    expect_read_error(bad, "disagrees with its integrity trailer");
}

TEST_F(VolumeIo, VdbProblemsAreNamed) {
    const fs::path good = dir_ / "good.vdb";
    write_volume(make_volume(5, 3, 7), good);
    {
        // The plain-OpenVDB rewrite itself must not break anything.
        rewrite_vdb(
            good, dir_ / "same.vdb", [](openvdb::GridPtrVec&) {}, Trailer::None);
        expect_same_volume(read_volume(dir_ / "same.vdb", {.allow_unverified_vdb = true}), read_volume(good));
    }
    struct Case {
        const char* what;
        std::function<void(openvdb::GridPtrVec&)> edit;
        const char* fragment;
    };
    const std::vector<Case> cases = {
        {"voxel size", [](auto& g) { float_grid(g, 1).setTransform(openvdb::math::Transform::createLinearTransform(1.0)); },
         "grid 'refined' does not map voxels to texel space"},
        {"offset", [](auto& g) { float_grid(g, 0).transform().postTranslate(openvdb::Vec3d(0.5, 0, 0)); },
         "does not map voxels to texel space"},
        {"rotation", [](auto& g) { float_grid(g, 0).transform().postRotate(std::numbers::pi / 2, openvdb::math::Z_AXIS); },
         "does not map voxels to texel space"},
        {"nan", [](auto& g) { float_grid(g, 1).tree().setValue(openvdb::Coord(1, 2, 3), std::numeric_limits<float>::quiet_NaN()); },
         "grid 'refined' has the non-finite value nan at voxel (1, 2, 3)"},
        {"inf background", [](auto& g) {
             auto& grid = float_grid(g, 0);
             grid.tree().root().setBackground(std::numeric_limits<float>::infinity(), /*updateChildNodes=*/true);
         },
         "non-finite"},
        {"format version", [](auto& g) { g[0]->insertMeta("reliefdf_format_version", openvdb::Int64Metadata(3)); }, "grid 'donnelly' has format version 3"},
        {"missing metadata", [](auto& g) { g[1]->removeMeta("depth_texels"); }, "grid 'refined' has no metadata 'depth_texels'"},
        {"metadata type", [](auto& g) {
             g[0]->removeMeta("width");
             g[0]->insertMeta("width", openvdb::Int32Metadata(5));
         },
         "metadata 'width' of grid 'donnelly' has type int32, expected int64"},
        {"disagreement", [](auto& g) { g[1]->insertMeta("source", openvdb::StringMetadata("other.png")); }, "disagree on source"},
        {"bake disagreement", [](auto& g) { g[1]->removeMeta("bake:gamma"); }, "disagree on bake"},
        {"version disagreement", [](auto& g) { g[1]->insertMeta("reliefdf_format_version", openvdb::Int64Metadata(1)); }, "disagree on format version"},
        {"wrap", [](auto& g) { g[1]->insertMeta("wrap", openvdb::StringMetadata("mirror")); }, "metadata 'wrap' of grid 'refined' is 'mirror', expected 'repeat' or 'clamp'"},
        {"variant", [](auto& g) { g[0]->insertMeta("variant", openvdb::StringMetadata("refined")); }, "metadata variant 'refined'"},
        {"outside", [](auto& g) { float_grid(g, 0).tree().setValue(openvdb::Coord(5, 0, 0), 1.0f); }, "active voxels outside the volume"},
        {"negative index", [](auto& g) { float_grid(g, 0).tree().setValue(openvdb::Coord(0, -1, 0), 1.0f); }, "active voxels outside the volume"},
        {"zero width", [](auto& g) {
             for (auto& grid : g) grid->insertMeta("width", openvdb::Int64Metadata(0));
         },
         "'width' of grid 'donnelly' is 0"},
        {"huge", [](auto& g) {
             for (auto& grid : g) grid->insertMeta("slices", openvdb::Int64Metadata(std::numeric_limits<int>::max()));
         },
         "exceed the limit"},
        {"parameter type", [](auto& g) { g[0]->insertMeta("param:x", openvdb::FloatMetadata(1)); }, "metadata 'param:x' of grid 'donnelly' has type float"},
        {"not float", [](auto& g) {
             auto other = openvdb::DoubleGrid::create();
             other->insertMeta(*g[0]);
             other->setTransform(g[0]->transform().copy());
             g[0] = other;
         },
         "holds double values, expected float"},
        {"no grids", [](auto& g) { g.clear(); }, "no grids"},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.what);
        const fs::path path = dir_ / "bad.vdb";
        rewrite_vdb(good, path, c.edit);
        expect_read_error(path, c.fragment);
    }
}

// --- grid names of earlier files ---

// The unsafe variants as earlier files named them, and their current names. Spelled out here rather
// than taken from volume_schema.h: these are the names the files hold.
const std::vector<std::pair<std::string, std::string>> kEarlierUnsafeNames = {{"donnelly_unsafe", "donnelly_exact"},
                                                                              {"refined_unsafe", "refined_exact"}};

// `name` as an earlier file spelled it (the name itself where earlier files spelled it the same).
std::string earlier_name(const std::string& name) {
    for (const auto& [current, earlier] : kEarlierUnsafeNames)
        if (name == current) return earlier;
    return name;
}

// Copies the .exr at `from` to `to` with plain OpenEXR, every channel, every "reliefdf:<grid>:<key>"
// attribute and every entry of reliefdf:variants renamed by `rename`.
void rewrite_exr_grid_names(const fs::path& from, const fs::path& to,
                            const std::function<std::string(const std::string&)>& rename) {
    Imf::InputFile in(from.c_str());
    const Imf::Header& source = in.header();
    const Imath::Box2i window = source.dataWindow();
    const int width = window.max.x - window.min.x + 1, height = window.max.y - window.min.y + 1;
    Imf::Header header(width, height);
    const std::string prefix = "reliefdf:";
    for (auto it = source.begin(); it != source.end(); ++it) {
        const std::string name = it.name();
        if (name == "channels") continue;
        std::string renamed = name;
        if (const std::size_t colon = name.find(':', prefix.size()); name.starts_with(prefix) && colon != std::string::npos)
            renamed = prefix + rename(name.substr(prefix.size(), colon - prefix.size())) + name.substr(colon);
        if (name == prefix + "variants") {
            std::string list;
            std::stringstream entries(source.typedAttribute<Imf::StringAttribute>(name).value());
            for (std::string entry; std::getline(entries, entry, ',');) {
                if (!list.empty()) list += ',';  // appended char by char: GCC 12 warns (-Wrestrict) on "" + string here
                list += rename(entry);
            }
            header.insert(name, Imf::StringAttribute(list));
        } else {
            header.insert(renamed, it.attribute());
        }
    }
    std::vector<std::vector<float>> pixels;
    Imf::FrameBuffer read, write;
    for (auto channel = source.channels().begin(); channel != source.channels().end(); ++channel) {
        header.channels().insert(rename(channel.name()), channel.channel());
        // Copied in the channel's own type (OpenEXR writes no converted pixels), in 4-byte slots.
        std::vector<float>& values = pixels.emplace_back(std::size_t(width) * std::size_t(height));
        const Imf::Slice slice(channel.channel().type, reinterpret_cast<char*>(values.data()), sizeof(float),
                               width * sizeof(float));
        read.insert(channel.name(), slice);
        write.insert(rename(channel.name()), slice);
    }
    in.setFrameBuffer(read);
    in.readPixels(window.min.y, window.max.y);
    Imf::OutputFile out(to.c_str(), header);
    out.setFrameBuffer(write);
    out.writePixels(height);
}

// The grid names `path` holds, as plain OpenVDB reads them.
std::vector<std::string> vdb_grid_names(const fs::path& path) {
    openvdb::io::File file(path.string());
    file.open(false);
    std::vector<std::string> names;
    for (auto name = file.beginName(); name != file.endName(); ++name) names.push_back(name.gridName());
    return names;
}

TEST_F(VolumeIo, FilesThatNameTheUnsafeVariantsAsEarlierFilesDidReadUnderTheirCurrentNames) {
    Volume volume = make_volume(5, 3, 7, {"donnelly", "donnelly_unsafe", "refined_unsafe"});
    volume.surface_depth.assign(15, 0.25f);
    const std::vector<std::string> earlier = {"donnelly", "donnelly_exact", "refined_exact"};
    {
        const fs::path current = dir_ / "current.vdb", old = dir_ / "earlier.vdb";
        write_volume(volume, current);
        rewrite_vdb(current, old, [](openvdb::GridPtrVec& grids) {
            for (auto& grid : grids)
                if (const std::string name = earlier_name(grid->getName()); name != grid->getName()) {
                    grid->setName(name);
                    grid->insertMeta("variant", openvdb::StringMetadata(name));
                }
        });
        std::vector<std::string> held = vdb_grid_names(old);
        std::erase(held, "surface");
        std::ranges::sort(held);
        EXPECT_EQ(held, earlier);  // the crafted file really holds the earlier names
        expect_same_volume(read_volume(old), volume);
        EXPECT_EQ(read_volume(old).surface_depth, volume.surface_depth);
    }
    for (const bool half : {false, true}) {
        SCOPED_TRACE(half ? "exr, half" : "exr");
        const fs::path current = dir_ / "current.exr", old = dir_ / "earlier.exr";
        write_volume(volume, current, {.half = half});
        rewrite_exr_grid_names(current, old, earlier_name);
        Imf::InputFile file(old.c_str());
        EXPECT_EQ(file.header().typedAttribute<Imf::StringAttribute>("reliefdf:variants").value(),
                  "donnelly,donnelly_exact,refined_exact");
        EXPECT_NE(file.header().channels().findChannel("refined_exact"), nullptr);
        EXPECT_EQ(file.header().channels().findChannel("refined_unsafe"), nullptr);
        EXPECT_NE(file.header().findTypedAttribute<Imf::StringAttribute>("reliefdf:refined_exact:method"), nullptr);
        const Volume read = read_volume(old);
        expect_same_metadata(read, volume);
        expect_same_volume(read, read_volume(current));  // the values, as --half rounded them
        EXPECT_EQ(read.surface_depth, volume.surface_depth);
    }
}

TEST_F(VolumeIo, AFileHoldingAnUnsafeVariantUnderBothItsNamesIsRefused) {
    const fs::path current = dir_ / "current.exr", both = dir_ / "both.exr";
    write_volume(make_volume(5, 3, 2, {"donnelly_unsafe", "refined"}), current);
    rewrite_exr_grid_names(current, both, [](const std::string& name) { return name == "refined" ? "donnelly_exact" : name; });
    expect_read_error(both, "two grids are named 'donnelly_unsafe'");
}

TEST(CanonicalGridName, IsTheCurrentNameOfAnEarlierSpellingAndAnyOtherNameItself) {
    for (const auto& [current, earlier] : kEarlierUnsafeNames) {
        EXPECT_EQ(canonical_grid_name(earlier), current);
        EXPECT_EQ(canonical_grid_name(current), current);
    }
    for (const char* name : {"donnelly", "refined", "cone0", "surface", "horizon", "exact", "donnelly_exact2", "Refined_exact", ""})
        EXPECT_EQ(canonical_grid_name(name), name);
}

TEST_F(VolumeIo, SurfaceProblemsAreRejected) {
    Volume volume = make_volume(3, 2, 2);
    volume.surface_depth.assign(6, 0.5f);
    volume.surface_depth[4] = float(volume.shape.depth_texels) * 1.01f;
    EXPECT_THROW(write_volume(volume, dir_ / "deep.vdb"), Error);
    volume.surface_depth.assign(5, 0.5f);
    EXPECT_THROW(write_volume(volume, dir_ / "short.exr"), Error);
    volume.surface_depth.clear();
    volume.grids[0].name = "surface";  // reserved
    EXPECT_THROW(write_volume(volume, dir_ / "named.vdb"), Error);
    EXPECT_TRUE(directory_entries().empty());

    // A VDB surface grid with voxels beyond the first slice.
    volume = make_volume(3, 2, 2);
    volume.surface_depth.assign(6, 0.5f);
    const fs::path good = dir_ / "good.vdb";
    write_volume(volume, good);
    const fs::path bad = dir_ / "bad.vdb";
    rewrite_vdb(good, bad, [](auto& g) {
        for (auto& grid : g)
            if (grid->getName() == "surface") openvdb::gridPtrCast<openvdb::FloatGrid>(grid)->tree().setValue(openvdb::Coord(1, 1, 1), 2.0f);
    });
    expect_read_error(bad, "beyond its single slice");
}

TEST_F(VolumeIo, HorizonMapProblemsAreNamed) {
    Volume volume = make_volume(5, 3, 7);
    volume.horizon = make_horizon_map(volume, 6);
    const fs::path good = dir_ / "good.vdb";
    write_volume(volume, good);
    const auto horizon_grid = [](openvdb::GridPtrVec& grids) -> openvdb::FloatGrid& {
        for (auto& grid : grids)
            if (grid->getName() == "horizon") return *openvdb::gridPtrCast<openvdb::FloatGrid>(grid);
        throw std::logic_error("no horizon grid");
    };
    struct Case {
        const char* what;
        std::function<void(openvdb::GridPtrVec&)> edit;
        const char* fragment;
    };
    const std::vector<Case> cases = {
        {"too few sectors", [&](auto& g) { horizon_grid(g).insertMeta("param:sectors", openvdb::Int64Metadata(3)); },
         "metadata 'param:sectors' of grid 'horizon' is 3, outside 4..256"},
        {"too many sectors", [&](auto& g) { horizon_grid(g).insertMeta("param:sectors", openvdb::Int64Metadata(1 << 20)); },
         "outside 4..256"},
        {"no min elevation", [&](auto& g) { horizon_grid(g).removeMeta("param:min_elevation_deg"); },
         "grid 'horizon' has no metadata 'param:min_elevation_deg'"},
        {"min elevation", [&](auto& g) { horizon_grid(g).insertMeta("param:min_elevation_deg", openvdb::DoubleMetadata(90)); },
         "is 90, outside (0, 90) degrees"},
        {"beyond its azimuths", [&](auto& g) { horizon_grid(g).tree().setValue(openvdb::Coord(0, 0, 6), 1.0f); },
         "grid 'horizon' has active voxels outside the volume"},
        {"negative tangent", [&](auto& g) { horizon_grid(g).tree().setValue(openvdb::Coord(1, 1, 1), -1.0f); },
         "negative or not finite"},
        {"nan tangent", [&](auto& g) {
             horizon_grid(g).tree().setValue(openvdb::Coord(1, 1, 1), std::numeric_limits<float>::quiet_NaN());
         },
         "negative or not finite"},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.what);
        const fs::path path = dir_ / "bad.vdb";
        rewrite_vdb(good, path, c.edit);
        expect_read_error(path, c.fragment);
    }

    // In the EXR: a sector count without its channels, and a half channel.
    const std::vector<std::pair<std::function<void(Imf::Header&)>, const char*>> exr_cases = {
        {[](Imf::Header& h) {
             h.insert("reliefdf:horizon:sectors", Imf::IntAttribute(8));
             h.insert("reliefdf:horizon:min_elevation_deg", Imf::DoubleAttribute(2));
         },
         "the horizon map has no channel 'horizon.0'"},
        {[](Imf::Header& h) {
             h.insert("reliefdf:horizon:sectors", Imf::IntAttribute(4));
             h.insert("reliefdf:horizon:min_elevation_deg", Imf::DoubleAttribute(2));
             h.channels().insert("horizon.0", Imf::Channel(Imf::HALF));
         },
         "channel 'horizon.0' is not FLOAT"},
        {[](Imf::Header& h) {
             h.insert("reliefdf:horizon:sectors", Imf::IntAttribute(4));
             h.channels().insert("horizon.0", Imf::Channel(Imf::FLOAT));
         },
         "attribute 'reliefdf:horizon:min_elevation_deg' is missing"},
        {[](Imf::Header& h) {
             h.channels().insert("horizon.0", Imf::Channel(Imf::FLOAT));
             h.insert("reliefdf:variants", Imf::StringAttribute("donnelly,horizon.0"));
         },
         "reserved name 'horizon.0'"},
    };
    for (const auto& [edit, fragment] : exr_cases) {
        SCOPED_TRACE(fragment);
        const fs::path path = dir_ / "bad.exr";
        write_plain_exr(path, "", edit);
        expect_read_error(path, fragment);
    }

    // Writers refuse a horizon map of another size and grids under its names.
    Volume other = make_volume(4, 3, 7);
    other.horizon = volume.horizon;
    EXPECT_NE(write_error(other, dir_ / "size.vdb").find("the horizon map has 5 x 3 samples, expected 4 x 3"), std::string::npos);
    for (const char* name : {"horizon", "horizon.1"}) {
        Volume named = make_volume(2, 2, 2, {"donnelly", name});
        EXPECT_NE(write_error(named, dir_ / "named.exr").find("not be 'bake', 'surface', 'horizon' or 'horizon.*'"),
                  std::string::npos)
            << name;
    }
    EXPECT_EQ(make_volume(2, 2, 2, {"donnelly", "horizons"}).grids.size(), 2u);
    EXPECT_NO_THROW(write_volume(make_volume(2, 2, 2, {"donnelly", "horizons"}), dir_ / "fine.exr"));
}

TEST_F(VolumeIo, VdbInactiveVoxelsReadAsBackground) {
    const fs::path good = dir_ / "good.vdb";
    const Volume volume = make_volume(4, 3, 2, {"donnelly"});
    write_volume(volume, good);
    // Tools may store "far" as a non-zero background; inactive voxels then read as that.
    rewrite_vdb(good, dir_ / "bg.vdb", [](auto& g) { float_grid(g, 0).tree().root().setBackground(7.5f, true); });
    const Volume read = read_volume(dir_ / "bg.vdb");
    for (std::size_t n = 0; n < volume.grids[0].values.size(); ++n)
        EXPECT_EQ(read.grids[0].values[n], volume.grids[0].values[n] == 0.0f ? 7.5f : volume.grids[0].values[n]);
}

// --- other readers ---

TEST_F(VolumeIo, OiioToolReadsTheExr) {
    const fs::path path = dir_ / "v.exr";
    write_volume(make_volume(5, 3, 7, {"refined", "alpha", "donnelly"}), path, {.half = true});
    const std::string command = "oiiotool --info -v '" + path.string() + "' 2>&1";
    FILE* pipe = ::popen(command.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    std::string output;
    char buffer[4096];
    while (const std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) output.append(buffer, n);
    const int status = ::pclose(pipe);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
        RELIEFDF_SKIP_OR_FAIL_MISSING_TOOL("oiiotool is not on PATH (package openimageio-tools)");
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << output;
    EXPECT_TRUE(std::regex_search(output, std::regex("15 x +9, 3 channel, half openexr"))) << output;
    EXPECT_NE(output.find("reliefdf:variants: \"refined,alpha,donnelly\""), std::string::npos) << output;
    EXPECT_NE(output.find("reliefdf:width: 5"), std::string::npos) << output;
}

// --- pyopenvdb ---

// Runs tests/check_vdb.py on `path`; returns its exit status, or -1 if it reports pyopenvdb missing.
int run_check_vdb(const fs::path& path, const std::string& arguments) {
    const std::string command = std::string("'") + RELIEFDF_SYSTEM_PYTHON + "' '" + RELIEFDF_CHECK_VDB_SCRIPT + "' '" +
                                path.string() + "' " + arguments;
    const int status = std::system(command.c_str());
    if (status == -1 || !WIFEXITED(status)) return 127;
    const int code = WEXITSTATUS(status);
    return code == 77 ? -1 : code;
}

TEST_F(VolumeIo, PyOpenVdbReadsTheFile) {
    if (!fs::exists(RELIEFDF_SYSTEM_PYTHON)) RELIEFDF_SKIP_OR_FAIL_MISSING_TOOL(RELIEFDF_SYSTEM_PYTHON << " not found");
    const fs::path path = dir_ / "v.vdb";
    write_volume(make_volume(5, 3, 7), path);
    const int status = run_check_vdb(path, "5 3 7 --grids refined,donnelly");
    if (status == -1)
        RELIEFDF_SKIP_OR_FAIL_MISSING_TOOL("pyopenvdb is not installed for " << RELIEFDF_SYSTEM_PYTHON << " (python3-openvdb)");
    EXPECT_EQ(status, 0);
    write_volume(make_volume(1, 4, 2), path, {.half = true});
    EXPECT_EQ(run_check_vdb(path, "1 4 2 --grids donnelly,refined"), 0);
    // The script must fail as well as pass.
    EXPECT_EQ(run_check_vdb(path, "1 4 3"), 1);
    EXPECT_EQ(run_check_vdb(path, "1 4 2 --grids donnelly"), 1);
}

}  // namespace
