#pragma once
/// @file egl_context.h
/// @brief (internal) A headless OpenGL 4.3 core context: EGL on Mesa's surfaceless platform
/// (EGL_MESA_platform_surfaceless) with no config (EGL_KHR_no_config_context) and no surface
/// (EGL_KHR_surfaceless_context). Under Mesa without a GPU it is llvmpipe.
#include <epoxy/egl.h>

namespace reliefdf::gl {

class EglContext {
public:
    /// Throws reliefdf::Error naming the step that failed and the EGL error.
    EglContext();
    ~EglContext();
    EglContext(const EglContext&) = delete;
    EglContext& operator=(const EglContext&) = delete;

    /// Makes the context current on the calling thread (GL calls go to it from then on).
    void make_current() const;

private:
    EGLDisplay display_ = EGL_NO_DISPLAY;
    EGLContext context_ = EGL_NO_CONTEXT;
};

}  // namespace reliefdf::gl
