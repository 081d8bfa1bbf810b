#include "egl_context.h"

#include <cstdio>
#include <cstring>
#include <string>

#include "reliefdf/runtime/error.h"

namespace reliefdf::gl {
namespace {

[[noreturn]] void fail(const char* api, const std::string& step) {
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", unsigned(eglGetError()));
    throw Error(std::string("no ") + api + " context: " + step + " (EGL error " + code + ")");
}

/// Whether the space-separated extension list names `name` exactly.
bool has_extension(const char* list, const char* name) {
    if (list == nullptr) return false;
    const std::size_t n = std::strlen(name);
    for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
    return false;
}

}  // namespace

EglContext::EglContext(GlApi api) : name_(api == GlApi::OpenGL43Core ? "OpenGL 4.3" : "OpenGL ES 3.0") {
    const std::string no_context = std::string("no ") + name_ + " context: ";
    // Client extensions: before a display exists, the EXT entry point is the one to ask for (libepoxy
    // resolves the EGL 1.5 core one only against an initialised display).
    const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!has_extension(client, "EGL_EXT_platform_base") || !has_extension(client, "EGL_MESA_platform_surfaceless"))
        throw Error(no_context + "EGL has no surfaceless platform (EGL_MESA_platform_surfaceless; install libegl-mesa0)");
    display_ = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display_ == EGL_NO_DISPLAY) fail(name_, "eglGetPlatformDisplay(surfaceless) failed");
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display_, &major, &minor)) fail(name_, "eglInitialize failed");
    const char* extensions = eglQueryString(display_, EGL_EXTENSIONS);
    for (const char* needed : {"EGL_KHR_no_config_context", "EGL_KHR_surfaceless_context"})
        if (!has_extension(extensions, needed)) throw Error(no_context + "the EGL display lacks " + needed);
    const bool es = api == GlApi::OpenGLES30;
    if (!eglBindAPI(es ? EGL_OPENGL_ES_API : EGL_OPENGL_API)) fail(name_, "eglBindAPI failed");
    const EGLint gl_attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 3,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    const EGLint es_attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0, EGL_NONE};
    context_ = eglCreateContext(display_, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, es ? es_attributes : gl_attributes);
    if (context_ == EGL_NO_CONTEXT) fail(name_, "eglCreateContext failed");
    make_current();
}

EglContext::~EglContext() {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
    // No eglTerminate: the display is one per process, shared by every tracer's context.
}

void EglContext::make_current() const {
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) fail(name_, "eglMakeCurrent failed");
}

}  // namespace reliefdf::gl
