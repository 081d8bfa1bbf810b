#include "volume_binding.h"

#include <nanobind/ndarray.h>
#include <nanobind/stl/filesystem.h>
#include <nanobind/stl/string.h>

#include <filesystem>
#include <string>

#include "reliefdf/runtime/error.h"
#include "reliefdf/io/volume_io.h"

namespace reliefdf::python {

namespace nb = nanobind;

namespace {

/// Read-only: the arrays are views into the volume, and a tracer relies on its grids as checked.
template <std::size_t N>
using View = nb::ndarray<nb::numpy, const float, nb::ndim<N>, nb::c_contig>;

View<3> grid_view(const Volume& volume, const Grid& grid, nb::handle owner) {
    const VolumeShape& s = volume.shape;
    return View<3>(grid.values.data(), {std::size_t(s.slices), std::size_t(s.height), std::size_t(s.width)}, owner);
}

void write(const Volume& volume, const std::filesystem::path& path, bool half) {
    if (!volume_format_from_path(path))
        throw nb::value_error(("unknown output extension '" + path.extension().string() + "' for '" + path.string() +
                               "' (use " + std::string(kVolumeExtensions) + ")")
                                  .c_str());
    nb::gil_scoped_release release;
    write_volume(volume, path, {.half = half});
}

Volume read(const std::filesystem::path& path, bool unverified) {
    nb::gil_scoped_release release;
    return read_volume(path, {.allow_unverified_vdb = unverified});
}

}  // namespace

nb::dict to_dict(const Parameters& parameters) {
    nb::dict out;
    for (const auto& [key, value] : parameters)
        out[key.c_str()] = std::visit([](const auto& v) { return nb::cast(v); }, value);
    return out;
}

void bind_volume(nb::module_& m) {
    nb::class_<Volume>(m, "Volume",
                       "A baked distance volume: one float32 grid per map variant over slices x height x width voxels "
                       "(texel units), the surface samples it was baked from, and its metadata. Made by bake() or read(); "
                       "immutable.")
        .def_prop_ro(
            "grids",
            [](nb::handle self) {
                const Volume& volume = nb::cast<const Volume&>(self);
                nb::dict grids;
                for (const Grid& grid : volume.grids) grids[grid.name.c_str()] = grid_view(volume, grid, self);
                return grids;
            },
            "The grids by name (\"donnelly\", \"refined\", \"cone0\", ...): read-only float32 arrays of shape "
            "(slices, height, width) that view the volume's memory (no copy) and keep it alive. Values are "
            "distances in texels.")
        .def_prop_ro(
            "surface",
            [](nb::handle self) -> nb::object {
                const Volume& volume = nb::cast<const Volume&>(self);
                if (volume.surface_depth.empty()) return nb::none();
                return nb::cast(View<2>(volume.surface_depth.data(),
                                        {std::size_t(volume.shape.height), std::size_t(volume.shape.width)}, self));
            },
            "The depth (texels below the top plane) of the height samples the grids were baked from: a read-only "
            "float32 array of shape (height, width), or None for a format 1 file.")
        .def_prop_ro(
            "shape",
            [](const Volume& v) { return nb::make_tuple(v.shape.slices, v.shape.height, v.shape.width); },
            "(slices, height, width), the shape of every grid.")
        .def_prop_ro(
            "depth", [](const Volume& v) { return v.shape.depth_texels; }, "The relief depth R the slices span, texels.")
        .def_prop_ro(
            "wrap", [](const Volume& v) { return std::string(to_string(v.wrap)); }, "\"repeat\" or \"clamp\".")
        .def_prop_ro(
            "source", [](const Volume& v) { return v.source; }, "The file name of the height map it was baked from.")
        .def_prop_ro(
            "format_version", [](const Volume& v) { return v.format_version; }, "The file layout version.")
        .def_prop_ro(
            "parameters", [](const Volume& v) { return to_dict(v.bake); },
            "The bake metadata shared by all grids (invert, channel, source size, reliefdf_version, ...) as a dict.")
        .def_prop_ro(
            "grid_parameters",
            [](const Volume& v) {
                nb::dict out;
                for (const Grid& grid : v.grids) out[grid.name.c_str()] = to_dict(grid.parameters);
                return out;
            },
            "Each grid's own parameters (how it was baked), by grid name.")
        .def("write", &write, nb::arg("path"), nb::kw_only(), nb::arg("half") = false,
             "Writes the volume to `path` (.vdb, .exr or .ktx2 with 16-bit texels, by the extension), atomically: on failure no "
             "file is left.\n\n"
             "half: store 16-bit floats (.vdb and .exr), each value rounded down (a lower bound stays one).\n"
             "Raises ValueError for an unknown extension and reliefdf.Error if the file cannot be written.")
        .def("__repr__", [](const Volume& v) {
            std::string names;
            for (const Grid& g : v.grids) names += (names.empty() ? "" : ", ") + g.name;
            return "<reliefdf.Volume " + std::to_string(v.shape.width) + "x" + std::to_string(v.shape.height) + "x" +
                   std::to_string(v.shape.slices) + " depth " + to_string(ParameterValue(v.shape.depth_texels)) + " wrap " +
                   std::string(to_string(v.wrap)) + " grids [" + names + "]>";
        });

    m.def("read", &read, nb::arg("path"), nb::kw_only(), nb::arg("unverified") = false,
          "Reads a volume written by reliefdf (.vdb, .exr or .ktx2, by the extension).\n\n"
          "unverified: also read a .vdb without reliefdf's integrity trailer (another tool's); OpenVDB then parses "
          "unchecked bytes.\nRaises reliefdf.Error for a missing, unreadable or damaged file.");
}

}  // namespace reliefdf::python
