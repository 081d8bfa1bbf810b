#pragma once
/// @file egl_context.h
/// @brief (internal) A headless OpenGL 4.3 core (or OpenGL ES 3.0) context: EGL on Mesa's
/// surfaceless platform (EGL_MESA_platform_surfaceless) with no config (EGL_KHR_no_config_context)
/// and no surface (EGL_KHR_surfaceless_context). Under Mesa without a GPU it is llvmpipe.
#include <epoxy/egl.h>

namespace reliefdf::gl {

/// The API of the context: the tracer's compute shaders need OpenGL 4.3; OpenGL ES 3.0 is what
/// the shader library's GLSL ES 3.00 subset targets (WebGL 2).
enum class GlApi { OpenGL43Core,
                   OpenGLES30 };

class EglContext {
public:
    /// Throws reliefdf::Error ("no OpenGL 4.3 context: ...", one line) naming the step that failed
    /// and the EGL error.
    explicit EglContext(GlApi api = GlApi::OpenGL43Core);
    ~EglContext();
    EglContext(const EglContext&) = delete;
    EglContext& operator=(const EglContext&) = delete;

    /// Makes the context current on the calling thread (GL calls go to it from then on).
    void make_current() const;

private:
    EGLDisplay display_ = EGL_NO_DISPLAY;
    EGLContext context_ = EGL_NO_CONTEXT;
    const char* name_;  ///< "OpenGL 4.3" or "OpenGL ES 3.0", for the messages
};

}  // namespace reliefdf::gl
