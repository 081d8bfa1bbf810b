#include "volume_textures.h"

#include <algorithm>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "reliefdf/runtime/error.h"
#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/relief_tracer.h"
#include "reliefdf/io/volume_io.h"
#include "reliefdf/runtime/volume_schema.h"

namespace reliefdf::gl {
namespace {

GLuint make_texture(GLenum target, GLint filter, GLint wrap_st) {
    GLuint texture = 0;
    glGenTextures(1, &texture);
    glBindTexture(target, texture);
    glTexParameteri(target, GL_TEXTURE_MIN_FILTER, filter);
    glTexParameteri(target, GL_TEXTURE_MAG_FILTER, filter);
    glTexParameteri(target, GL_TEXTURE_WRAP_S, wrap_st);
    glTexParameteri(target, GL_TEXTURE_WRAP_T, wrap_st);
    glTexParameteri(target, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
    glTexParameteri(target, GL_TEXTURE_MAX_LEVEL, 0);
    return texture;
}

}  // namespace

VolumeTextures::VolumeTextures(const Volume& volume, const GpuTracerOptions& options) {
    const VolumeShape& s = volume.shape;
    if (volume.surface_depth.size() != std::size_t(s.width) * std::size_t(s.height) || s.width < 1 || s.height < 1)
        throw std::invalid_argument("reliefdf_gl: the volume has no surface samples (a format 1 file?)");
    // The C++ tracer's checks, and the grids and cone it would step.
    const HeightField field(s.width, s.height, volume.surface_depth, volume.wrap);
    const ReliefTracer reference(volume, field);
    const std::optional<ConeBinning> binning = reference.refined_binning();
    if (binning && reference.refined_lookup() != Lookup::Trilinear)
        throw std::invalid_argument("reliefdf_gl: the refined and cone grids are baked for " +
                                    std::string(to_string(reference.refined_lookup())) +
                                    " lookups; the GLSL tracer steps trilinear grids only (bake --lookup trilinear)");

    // The grids the shader may step, stacked along z in the tracer's order.
    std::vector<const Grid*> stack;
    MapBlock& m = map_;
    m.donnelly_layer = m.refined_layer = m.cone_layer = -1;
    if (const Grid* d = volume.find(kDonnellyGrid)) m.donnelly_layer = int(stack.size()) * s.slices, stack.push_back(d);
    if (const Grid* r = volume.find(kRefinedGrid)) m.refined_layer = int(stack.size()) * s.slices, stack.push_back(r);
    m.cone_bands = m.cone_sectors = 1;
    if (binning) {
        m.max_angle = float(binning->max_angle);
        m.cone_bands = binning->bands;
        m.cone_sectors = binning->sectors;
        m.cone_band_spacing = binning->spacing == BandSpacing::Grazing ? 1 : 0;  // RELIEF_BANDS_*
        if (reference.binning() != nullptr) {
            m.cone_layer = int(stack.size()) * s.slices;
            for (int b = 0; b < binning->count(); ++b) stack.push_back(volume.find(cone_grid_name(b)));
        }
    }
    m.width = s.width;
    m.height = s.height;
    m.slices = s.slices;
    m.wrap = volume.wrap == WrapMode::Repeat ? 0 : 1;  // RELIEF_WRAP_*
    m.depth_texels = float(s.depth_texels);
    m.half_voxel_diagonal = float(s.half_voxel_diagonal());

    const std::int64_t layers = std::int64_t(stack.size()) * s.slices;
    GLint max_3d = 0, max_2d = 0;
    glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &max_3d);
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_2d);
    const AtlasLayout atlas_shape = atlas_layout(int(std::min<std::int64_t>(layers, 1 << 30)));
    const std::int64_t atlas_w = std::int64_t(s.width) * atlas_shape.cols, atlas_h = std::int64_t(s.height) * atlas_shape.rows;
    if (options.texture == VolumeTexture::Texture3D ? (s.width > max_3d || s.height > max_3d || layers > max_3d)
                                                    : (atlas_w > max_2d || atlas_h > max_2d))
        throw Error("the volume (" + std::to_string(s.width) + " x " + std::to_string(s.height) + " x " + std::to_string(layers) +
                    " stacked slices) exceeds this GL's texture size limits (3D " + std::to_string(max_3d) + ", 2D " +
                    std::to_string(max_2d) + ")");

    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    const GLint wrap = volume.wrap == WrapMode::Repeat ? GL_REPEAT : GL_CLAMP_TO_EDGE;
    const GLint filter = options.filter == TrilinearFilter::Hardware ? GL_LINEAR : GL_NEAREST;
    volume_ = make_texture(GL_TEXTURE_3D, filter, wrap);
    atlas_ = make_texture(GL_TEXTURE_2D, GL_NEAREST, GL_CLAMP_TO_EDGE);
    if (options.texture == VolumeTexture::Texture3D) {
        glBindTexture(GL_TEXTURE_3D, volume_);
        glTexImage3D(GL_TEXTURE_3D, 0, GL_R32F, s.width, s.height, GLsizei(layers), 0, GL_RED, GL_FLOAT, nullptr);
        for (std::size_t i = 0; i < stack.size(); ++i)
            glTexSubImage3D(GL_TEXTURE_3D, 0, 0, 0, GLint(i) * s.slices, s.width, s.height, s.slices, GL_RED, GL_FLOAT,
                            stack[i]->values.data());
    } else {
        // Slice l of the stack at tile (l % cols, l / cols), as the .exr atlas places slice k.
        glBindTexture(GL_TEXTURE_2D, atlas_);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_R32F, GLsizei(atlas_w), GLsizei(atlas_h), 0, GL_RED, GL_FLOAT, nullptr);
        const std::size_t slice = std::size_t(s.width) * std::size_t(s.height);
        for (std::int64_t l = 0; l < layers; ++l)
            glTexSubImage2D(GL_TEXTURE_2D, 0, GLint(l % atlas_shape.cols) * s.width, GLint(l / atlas_shape.cols) * s.height,
                            s.width, s.height, GL_RED, GL_FLOAT,
                            stack[std::size_t(l / s.slices)]->values.data() + std::size_t(l % s.slices) * slice);
    }
    surface_ = make_texture(GL_TEXTURE_2D, GL_NEAREST, GL_CLAMP_TO_EDGE);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R32F, s.width, s.height, 0, GL_RED, GL_FLOAT, volume.surface_depth.data());
}

VolumeTextures::~VolumeTextures() {
    const GLuint textures[] = {volume_, atlas_, surface_};
    glDeleteTextures(3, textures);
}

}  // namespace reliefdf::gl
