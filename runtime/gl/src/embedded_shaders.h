#pragma once
/// @file embedded_shaders.h
/// @brief (internal) The texts of runtime/shaders, embedded at build time (cmake/embed_text.cmake).
namespace reliefdf::gl::shaders {
extern const char* const kTraceLibrary;     ///< reliefdf_trace.glsl
extern const char* const kTraceBatch;       ///< reliefdf_trace_batch.comp.glsl
extern const char* const kParallaxExample;  ///< examples/relief_parallax.frag.glsl
}  // namespace reliefdf::gl::shaders
