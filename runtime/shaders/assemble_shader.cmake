# cmake -DOUT=file -DHEADER="#version 450" -DTRILINEAR=RELIEFDF_TRILINEAR_MANUAL -DINPUTS="a.glsl;b.glsl" -P assemble_shader.cmake:
# one shader source, as a user assembles it: the #version line, the RELIEFDF_TRILINEAR switch, then
# the inputs in order (reliefdf_trace.glsl first).
set(text "${HEADER}\n#define RELIEFDF_TRILINEAR ${TRILINEAR}\n")
foreach(input ${INPUTS})
  file(READ "${input}" part)
  string(APPEND text "${part}")
endforeach()
file(WRITE "${OUT}.tmp" "${text}")
file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
