// relief_parallax.frag.glsl: the smallest fragment shader that relief-maps a plane with
// reliefdf_trace.glsl. Prepend "#version 300 es" (or "#version 430") and reliefdf_trace.glsl.
// v_entry is the texel-space point where the view ray meets the top plane, v_view the view ray's
// direction in the same space (z down into the relief), both interpolated from the vertex shader.

uniform ReliefMap u_map;
uniform sampler3D u_volume;   // the stacked grids, GL_NEAREST (manual trilinear)
uniform sampler2D u_surface;  // Volume::surface_depth, R32F
uniform sampler2D u_color;    // the colour texture, one copy per tile

in vec2 v_entry;
in vec3 v_view;
out vec4 o_color;

void main() {
    ReliefTraceOptions options = ReliefTraceOptions(RELIEF_VARIANT_REFINED, RELIEF_MODE_CONVERGE, 0.05, 1.0, 64, 16);
    vec3 d = normalize(v_view);
    ReliefHit h = relief_trace(u_volume, u_surface, u_map, v_entry.x, v_entry.y, d, options);
    if (!h.hit) discard;
    vec2 uv = h.p.xy / vec2(float(u_map.width), float(u_map.height));
    // Self-shadowing toward a light 50 degrees up: the reverse query.
    vec3 to_light = normalize(vec3(0.5, 0.3, -0.8));
    float shade = relief_visible(u_surface, u_map, h.p.x, h.p.y, h.p.z, to_light) ? 1.0 : 0.4;
    o_color = vec4(texture(u_color, uv).rgb * shade, 1.0);
}
