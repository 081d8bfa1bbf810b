// bake_file (bake_file.h): the file-level bake against the library steps it is made of (load,
// bake_volume, write_volume), its two error types, and its incremental skip.
#include <gtest/gtest.h>
#include <openssl/sha.h>
#include <sys/stat.h>

#include <filesystem>
#include <stdexcept>
#include <string>

#include "reliefdf/bake/bake_file.h"
#include "reliefdf/image/height_map_loader.h"
#include "reliefdf/runtime/error.h"
#include "reliefdf/io/volume_io.h"
#include "reliefdf/runtime/volume_schema.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;
using namespace reliefdf;
using reliefdf::test::read_bytes;
using reliefdf::test::TempDir;
using reliefdf::test::write_bytes;

/// SHA-256 by OpenSSL's one-shot SHA256(), as lowercase hex: the reference for the recorded hashes.
std::string sha256_reference(const std::string& bytes) {
    unsigned char digest[SHA256_DIGEST_LENGTH];
    SHA256(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), digest);
    std::string hex;
    for (unsigned char byte : digest) {
        static constexpr char kDigits[] = "0123456789abcdef";
        hex += kDigits[byte >> 4];
        hex += kDigits[byte & 15];
    }
    return hex;
}

/// A copy of data/bricks.png, resized to 32 x 32 by the options, so that bakes take milliseconds.
class BakeFileTest : public ::testing::Test {
protected:
    const TempDir temp_{"reliefdf-bake-file"};
    const fs::path dir_ = temp_.path();
    const fs::path input_ = dir_ / "bricks.png";
    FileBakeOptions options_;

    void SetUp() override {
        fs::copy_file(fs::path(RELIEFDF_DATA_DIR) / "bricks.png", input_);
        options_.resize = std::pair{32, 32};
        options_.bake.slices = 4;
        options_.bake.variant = BakeVariant::Both;
    }

    /// An identity of the file at `path` that any rewrite changes (write_volume renames a new file onto it).
    static std::pair<ino_t, std::string> identity(const fs::path& path) {
        struct stat st {};
        EXPECT_EQ(::stat(path.c_str(), &st), 0) << path;
        return {st.st_ino, std::to_string(st.st_mtim.tv_sec) + "." + std::to_string(st.st_mtim.tv_nsec)};
    }
};

TEST_F(BakeFileTest, WritesTheSameBytesAsLoadingBakingAndWritingStepByStep) {
    for (const char* name : {"out.exr", "out.vdb"}) {
        SCOPED_TRACE(name);
        const FileBakeResult result = bake_file(input_, dir_ / name, options_);
        EXPECT_FALSE(result.up_to_date);
        EXPECT_EQ(result.shape.width, 32);
        EXPECT_EQ(result.shape.slices, 4);
        EXPECT_EQ(result.grids, (std::vector<std::string>{kDonnellyGrid, kRefinedGrid}));

        // The same steps by hand: load, depth = 32 / 16, bake, record, write.
        HeightMapOptions load;
        load.resize = options_.resize;
        const HeightMap map = load_height_map(input_, load);
        BakeOptions bake = options_.bake;
        bake.depth_texels = 2.0;
        bake.source = "bricks.png";
        bake.source_parameters = source_parameters(probe_height_map(input_), load, false);
        bake.source_parameters[kBakeInputSha256] = sha256_reference(read_bytes(input_));
        bake.source_parameters[kBakeOptionsSha256] = sha256_reference(canonical_bake_options(options_));
        const Volume reference =
            bake_volume(HeightField(map.width, map.height, heights_to_depths(map.heights, 2.0, false), WrapMode::Repeat), bake);
        const fs::path reference_file = dir_ / (std::string("reference") + fs::path(name).extension().string());
        write_volume(reference, reference_file);

        // The bytes of either format are a function of the volume alone.
        EXPECT_TRUE(read_bytes(dir_ / name) == read_bytes(reference_file));
    }
}

TEST_F(BakeFileTest, BadOptionValuesThrowInvalidArgumentAndWriteNothing) {
    const auto expect_refused = [&](const FileBakeOptions& options, const fs::path& output, const std::string& mention) {
        try {
            bake_file(input_, output, options);
            ADD_FAILURE() << "accepted; expected a complaint about " << mention;
        } catch (const std::invalid_argument& e) {
            EXPECT_NE(std::string(e.what()).find(mention), std::string::npos) << e.what();
            EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
        }
        EXPECT_FALSE(fs::exists(output));
    };
    FileBakeOptions o = options_;
    o.bake.slices = 0;
    expect_refused(o, dir_ / "out.exr", "--slices");
    o = options_;
    o.resize = std::pair{0, 32};
    expect_refused(o, dir_ / "out.exr", "--resize");
    o = options_;
    o.depth = -1.0;
    expect_refused(o, dir_ / "out.exr", "--depth");
    o = options_;
    o.channel = -1;
    expect_refused(o, dir_ / "out.exr", "--channel");
    o = options_;
    o.bake.variant = BakeVariant::Donnelly;
    o.bake.cone_bins = 4;
    expect_refused(o, dir_ / "out.exr", "--cones needs --variant refined or both");
    o = options_;
    o.bake.cone_bins = 6;
    expect_refused(o, dir_ / "out.exr", "not a multiple of --cone-sectors 4");
    o = options_;
    o.bake.horizon = HorizonOptions{.sectors = 3};
    expect_refused(o, dir_ / "out.exr", "--horizon");
    o = options_;
    o.bake.max_angle_deg = 90;  // found by bake_volume, after the image is loaded
    expect_refused(o, dir_ / "out.exr", "max_angle_deg");
    expect_refused(options_, dir_ / "out.png", "unknown output extension '.png'");
}

TEST_F(BakeFileTest, FileProblemsThrowReliefdfErrorAndLeaveAnOlderOutputIntact) {
    write_bytes(dir_ / "out.exr", "older output");
    const auto expect_error = [&](const fs::path& input, const FileBakeOptions& options, const std::string& mention) {
        try {
            bake_file(input, dir_ / "out.exr", options);
            ADD_FAILURE() << "accepted; expected a complaint about " << mention;
        } catch (const std::invalid_argument& e) {
            ADD_FAILURE() << "a usage error for a file problem: " << e.what();
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(mention), std::string::npos) << e.what();
        }
        EXPECT_EQ(read_bytes(dir_ / "out.exr"), "older output");
    };
    expect_error(dir_ / "missing.png", options_, "missing.png");
    write_bytes(dir_ / "garbage.png", "not an image");
    expect_error(dir_ / "garbage.png", options_, "garbage.png");
    FileBakeOptions small = options_;
    small.max_voxels = 100;
    expect_error(input_, small, "--max-voxels");
    try {
        bake_file(input_, dir_ / "no-such-dir" / "out.exr", options_);
        ADD_FAILURE() << "wrote into a missing directory";
    } catch (const std::invalid_argument&) {
        ADD_FAILURE() << "a usage error for a missing directory";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
    }
}

TEST_F(BakeFileTest, ARerunSkipsAnUpToDateOutputWithoutRewritingItAndForceRebakesIt) {
    const fs::path output = dir_ / "out.exr";
    ASSERT_FALSE(bake_file(input_, output, options_).up_to_date);
    const std::string bytes = read_bytes(output);
    const auto first = identity(output);

    const FileBakeResult again = bake_file(input_, output, options_);
    EXPECT_TRUE(again.up_to_date);
    EXPECT_EQ(again.shape.width, 32);
    EXPECT_EQ(again.grids, (std::vector<std::string>{kDonnellyGrid, kRefinedGrid}));
    EXPECT_EQ(identity(output), first) << "an up-to-date output was rewritten";

    // Options that do not change the bytes do not count.
    FileBakeOptions limits = options_;
    limits.max_voxels = std::uint64_t(1) << 20;
    limits.bake.progress = [](BakeStage, int, int) {};
    EXPECT_TRUE(bake_file(input_, output, limits).up_to_date);

    FileBakeOptions forced = options_;
    forced.force = true;
    EXPECT_FALSE(bake_file(input_, output, forced).up_to_date);
    EXPECT_NE(identity(output), first) << "--force did not rewrite the output";
    EXPECT_EQ(read_bytes(output), bytes) << "the bake is not deterministic";
}

// A writer killed with -9 leaves its temporary; a rerun that finds the output up to date writes
// nothing, and still removes it.
TEST_F(BakeFileTest, ARerunThatFindsTheOutputUpToDateRemovesTemporariesOfDeadWriters) {
    const fs::path output = dir_ / "out.vdb";
    ASSERT_FALSE(bake_file(input_, output, options_).up_to_date);
    const fs::path dead = dir_ / (".out.vdb.tmp-" + std::to_string(test::dead_pid()) + "-0");
    const fs::path live = dir_ / (".out.vdb.tmp-" + std::to_string(::getppid()) + "-0");  // our parent runs
    test::write_bytes(dead, "left by a killed bake");
    test::write_bytes(live, "being written");
    EXPECT_TRUE(bake_file(input_, output, options_).up_to_date);
    EXPECT_FALSE(fs::exists(dead));
    EXPECT_TRUE(fs::exists(live));
}

TEST_F(BakeFileTest, AChangedInputOptionOrFileNameOrADamagedOutputIsRebaked) {
    const fs::path output = dir_ / "out.exr";
    bake_file(input_, output, options_);

    FileBakeOptions deeper = options_;
    deeper.depth = 3.0;
    EXPECT_FALSE(bake_file(input_, output, deeper).up_to_date);
    EXPECT_EQ(read_volume(output).shape.depth_texels, 3.0);
    EXPECT_FALSE(bake_file(input_, output, options_).up_to_date);

    // Other bytes under the same name: data/dunes.png.
    fs::copy_file(fs::path(RELIEFDF_DATA_DIR) / "dunes.png", input_, fs::copy_options::overwrite_existing);
    EXPECT_FALSE(bake_file(input_, output, options_).up_to_date);
    EXPECT_EQ(read_volume(output).bake.at(kBakeInputSha256), ParameterValue(sha256_reference(read_bytes(input_))));

    // The same bytes under another name: Volume::source would be stale.
    fs::copy_file(input_, dir_ / "renamed.png");
    EXPECT_FALSE(bake_file(dir_ / "renamed.png", output, options_).up_to_date);
    EXPECT_EQ(read_volume(output).source, "renamed.png");

    std::string damaged = read_bytes(output);
    damaged.resize(damaged.size() / 2);
    write_bytes(output, damaged);
    EXPECT_FALSE(bake_file(dir_ / "renamed.png", output, options_).up_to_date);
    EXPECT_TRUE(bake_file(dir_ / "renamed.png", output, options_).up_to_date);
}

TEST(CanonicalBakeOptions, ChangesWithEveryOptionThatChangesTheBytesAndWithNoOther) {
    const FileBakeOptions base;
    const std::string text = canonical_bake_options(base);
    EXPECT_EQ(text, canonical_bake_options(base));
    const auto differs = [&](auto change) {
        FileBakeOptions o = base;
        change(o);
        return canonical_bake_options(o) != text;
    };
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.bake.slices = 17; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.bake.variant = BakeVariant::Refined; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.bake.donnelly_method = DonnellyMethod::ExactCgal; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.bake.lateral_subdivision = FileBakeOptions{}.bake.lateral_subdivision + 1; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.bake.interpolate_slices_up_to = FileBakeOptions{}.bake.interpolate_slices_up_to + 0.25; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.bake.max_angle_deg = 60; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.bake.directions = FileBakeOptions{}.bake.directions + 1; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.bake.cone_bins = 8; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.bake.cone_sectors = 2; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.bake.cone_band_spacing = BandSpacing::Grazing; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.bake.unsafe.donnelly_unsafe = true; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.bake.lookup = Lookup::Nearest; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.bake.unsafe.refined_unsafe = true; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.bake.horizon = HorizonOptions{}; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.depth = 1.5; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.resize = std::pair{8, 8}; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.channel = 0; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.invert = true; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.wrap = WrapMode::Clamp; }));
    EXPECT_TRUE(differs([](FileBakeOptions& o) { o.half = true; }));
    EXPECT_FALSE(differs([](FileBakeOptions& o) { o.max_voxels = 5; }));
    EXPECT_FALSE(differs([](FileBakeOptions& o) { o.max_memory_bytes = 5; }));
    EXPECT_FALSE(differs([](FileBakeOptions& o) { o.force = true; }));
    EXPECT_FALSE(differs([](FileBakeOptions& o) { o.bake.source = "elsewhere.png"; }));
}

}  // namespace
