#pragma once
// Helpers more than one test file needs: files and temporary directories, and scenes (a test map's
// height field with the exact CGAL ray caster over it and, when asked for, a baked volume). The test
// maps themselves are in test_maps.h.
//
// Everything here is inline and header-only. test_cli includes it for the file helpers without
// linking the library (it runs the binary): the scene part only needs the headers on its include path.

#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "reliefdf/runtime/angles.h"
#include "reliefdf/bake/bake_volume.h"
#include "reliefdf/runtime/volume_schema.h"
#include "reliefdf/reference/exact_ray.h"
#include "reliefdf/image/height_map_loader.h"
#include "reliefdf/bake/refined_distance.h"
#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/volume.h"
#include "test_maps.h"

namespace reliefdf::test {

// ---------------------------------------------------------------------------------------------------
// Files and directories

/// The whole file, byte for byte ("" if it cannot be read).
inline std::string read_bytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Creates or truncates `path` and writes exactly `bytes` to it.
/// A pid no process has: a child's, after it has exited and been reaped.
inline pid_t dead_pid() {
    const pid_t child = ::fork();
    if (child == 0) ::_exit(0);
    int status = 0;
    ::waitpid(child, &status, 0);
    return child;
}

inline void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    out.close();
    if (!out) ADD_FAILURE() << "cannot write " << path;
}

/// A fresh, empty directory under the system's temporary directory, removed with everything in it
/// when this goes out of scope, entries a test made read-only (or unreadable) included.
class TempDir {
public:
    explicit TempDir(const std::string& prefix = "reliefdf-test") {
        std::string templ = (std::filesystem::temp_directory_path() / (prefix + "-XXXXXX")).string();
        if (::mkdtemp(templ.data()) == nullptr)
            throw std::runtime_error("cannot create a temporary directory " + templ + ": " + std::strerror(errno));
        path_ = templ;
    }
    ~TempDir() {
        namespace fs = std::filesystem;
        std::error_code ec;
        // Give the owner access back so that everything can go.
        for (auto it = fs::recursive_directory_iterator(path_, ec); !ec && it != fs::recursive_directory_iterator();
             it.increment(ec))
            if (!it->is_symlink()) fs::permissions(it->path(), fs::perms::owner_all, fs::perm_options::add, ec);
        fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
        fs::remove_all(path_, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    const std::filesystem::path& path() const { return path_; }

private:
    std::filesystem::path path_;
};

// ---------------------------------------------------------------------------------------------------
// Tools the tests run

/// Whether RELIEFDF_REQUIRE_TOOLS=1 is in the environment. The test scripts set it: they install every
/// tool a test runs (oiiotool, the system python with pyopenvdb), so there a missing tool means a broken
/// set-up, not a test that cannot apply.
inline bool tools_required() {
    const char* env = std::getenv("RELIEFDF_REQUIRE_TOOLS");
    return env != nullptr && std::string_view(env) == "1";
}

/// In a test body, when a tool the test runs is missing: skips the test with the message `why` (it is
/// streamed, so it may be a chain such as `path << " not found"`; name the tool and its package), or,
/// under RELIEFDF_REQUIRE_TOOLS=1, fails it with that message. A macro, because GTEST_SKIP and FAIL
/// return from the function they are written in.
#define RELIEFDF_SKIP_OR_FAIL_MISSING_TOOL(why)                                        \
    do {                                                                               \
        if (::reliefdf::test::tools_required()) {                                      \
            FAIL() << why << " (RELIEFDF_REQUIRE_TOOLS is set: a missing tool fails)"; \
        }                                                                              \
        GTEST_SKIP() << why;                                                           \
    } while (false)

// ---------------------------------------------------------------------------------------------------
// Height fields and scenes

/// The height field of `map` (heights in [0, 1], 1 = top) for a relief `depth_texels` deep.
inline HeightField make_field(const TestMap& map, WrapMode wrap, double depth_texels) {
    return HeightField(map.width, map.height, heights_to_depths(map.heights, depth_texels, false), wrap);
}

/// The maps the tracers are checked on: two random maps (one clamped), a smooth one, and the
/// adversarial shapes of at least 16 texels.
inline std::vector<std::pair<TestMap, WrapMode>> tracer_maps() {
    std::vector<std::pair<TestMap, WrapMode>> out;
    out.emplace_back(random_map(12, 10, 4), WrapMode::Repeat);
    out.emplace_back(smooth_map(16, 16, 2), WrapMode::Repeat);
    out.emplace_back(random_map(9, 11, 8), WrapMode::Clamp);
    for (auto& m : adversarial_maps())
        if (m.width * m.height >= 16) out.emplace_back(std::move(m), WrapMode::Repeat);
    return out;
}

/// A test map, how it wraps, and the shape of the volume baked from it.
struct MapCase {
    TestMap map;
    WrapMode wrap = WrapMode::Repeat;
    int slices = 4;
    double depth = 4;  ///< R, texels
};

/// What a Scene bakes besides its field and caster.
struct SceneOptions {
    /// > 0: bake a volume of this many slices: the Donnelly map ("donnelly").
    int slices = 0;
    /// With slices: also the refined map ("refined") and, when the binning has more than one bin, one
    /// cone map per bin ("cone0", "cone1", ...), with the parameters bake_volume gives them.
    std::optional<RefinedOptions> refined = {};
    /// With slices: the unsafe grids to add (refined_unsafe over the refined options' cone, else 80°).
    UnsafeVariants unsafe = {};
    /// The caster holds the surface as far sideways as a ray of this polar angle travels from the top
    /// plane down to the floor (plus two texels): every such ray finds its first hit.
    double max_ray_angle = radians(85);
    /// Whether to build the caster: its AABB tree over the tiled surface is much of a small scene's
    /// cost, and a scene whose exact hits come from elsewhere (a cache) needs none. Without it, caster
    /// is null and exact() throws; Scene::reach is what a caster would be built with.
    bool exact_caster = true;
};

/// A test map as the tracer and bake tests see it: its height field, the exact ray caster over it
/// (the ground truth), and optionally a baked volume.
struct Scene {
    std::string name;
    double depth;                            ///< R, texels
    std::unique_ptr<HeightField> field;      ///< on the heap: the caster refers to it, and scenes move
    double reach;                            ///< the caster's (ExactRayCaster's constructor), texels: from SceneOptions::max_ray_angle
    std::unique_ptr<ExactRayCaster> caster;  ///< null unless SceneOptions::exact_caster
    Volume volume;                           ///< shape (0 slices without a bake) and wrap; the grids SceneOptions asked for

    Scene(const TestMap& map, WrapMode wrap, double depth_texels, const SceneOptions& options = {})
        : name(map.name), depth(depth_texels), reach(depth_texels * std::tan(options.max_ray_angle) + 2) {
        field = std::make_unique<HeightField>(make_field(map, wrap, depth_texels));
        if (options.exact_caster) caster = std::make_unique<ExactRayCaster>(*field, reach);
        volume.shape = {map.width, map.height, options.slices, depth_texels};
        volume.wrap = wrap;
        if (options.slices > 0) bake(options);
    }

    /// The distance along d from the top-plane entry at texel (x, y) to the first hit.
    double exact(double x, double y, const Direction& d) const {
        if (!caster) throw std::logic_error("scene " + name + " was built without an exact caster");
        return caster->first_hit(Ray{x, y, 0, d});
    }

    /// The values of grid `grid_name`; throws when the scene did not bake it.
    const std::vector<float>& values(const std::string& grid_name) const {
        const Grid* g = volume.find(grid_name);
        if (g == nullptr) throw std::logic_error("scene " + name + " has no grid '" + grid_name + "'");
        return g->values;
    }

    /// Parameter `key` of grid `grid_name`, a number; throws when there is none.
    double number(const std::string& grid_name, const std::string& key) const {
        const Grid* g = volume.find(grid_name);
        const auto it = g ? g->parameters.find(key) : Parameters::const_iterator{};
        const std::optional<double> value = g && it != g->parameters.end() ? as_number(it->second) : std::nullopt;
        if (!value)
            throw std::logic_error("scene " + name + " has no numeric parameter '" + key + "' of grid '" + grid_name + "'");
        return *value;
    }

private:
    /// Through bake_volume, as every volume is assembled: a test binning becomes its options.
    void bake(const SceneOptions& options) {
        BakeOptions o;
        o.slices = options.slices;
        o.depth_texels = depth;
        o.variant = options.refined ? BakeVariant::Both : BakeVariant::Donnelly;
        if (options.refined) {
            const ConeBinning& binning = options.refined->binning;
            o.max_angle_deg = degrees(binning.max_angle);
            // The bake converts back to radians: the test's rays must meet exactly its binning.
            if (radians(o.max_angle_deg) != binning.max_angle)
                throw std::logic_error("scene " + name + ": the max angle does not round-trip through degrees");
            o.directions = options.refined->directions;
            o.lookup = options.refined->lookup;
            o.cone_bins = binning.count() > 1 ? binning.count() : 0;
            o.cone_sectors = binning.sectors;
            o.cone_band_spacing = binning.spacing;
        }
        o.unsafe = options.unsafe;
        volume = bake_volume(*field, o);
    }
};

}  // namespace reliefdf::test
