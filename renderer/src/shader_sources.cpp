#include "shader_sources.hpp"

namespace gridlight::detail {

const char* const kMeshVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_color;
layout(location = 3) in vec2 a_uv;
uniform mat4 u_model_view;
uniform mat4 u_projection;
uniform mat3 u_normal_matrix;
out vec3 v_eye_position;
out vec3 v_normal;
out vec3 v_color;
out vec2 v_uv;
void main() {
  vec4 eye = u_model_view * vec4(a_position, 1.0);
  v_eye_position = eye.xyz;
  v_normal = u_normal_matrix * a_normal;
  v_color = a_color;
  v_uv = a_uv;
  gl_Position = u_projection * eye;
}
)";

// Compiled once per (SHADING, COLOR_SOURCE) pair, defined before this text: llvmpipe executes both
// sides of a uniform branch (texture fetch included), so specialised variants run much faster.
const char* const kMeshFragmentShaderBody = R"(
in vec3 v_eye_position;
in vec3 v_normal;
in vec3 v_color;
in vec2 v_uv;
uniform vec3 u_color;             // RGB 0..1
uniform sampler2D u_texture;      // rows top-down, so OBJ's bottom-up v is flipped
uniform vec3 u_light_direction;   // eye space, the direction light travels, unit length
uniform float u_ambient;
uniform float u_diffuse;
uniform float u_specular;
uniform float u_shininess;
uniform bool u_two_sided;
uniform vec2 u_depth_range;       // eye distances mapped to red .. blue for SHADING 3
out vec4 o_color;

// SHADING: 0 unlit, 1 Lambert, 2 Phong, 3 colour by depth. COLOR_SOURCE: 0 uniform, 1 vertex,
// 2 texture.
void main() {
#if SHADING == 3
  // Red (near) through yellow, green, cyan to blue (far): easy to read on any background.
  float t = clamp((-v_eye_position.z - u_depth_range.x) / max(u_depth_range.y - u_depth_range.x, 1e-9), 0.0, 1.0);
  o_color = vec4(clamp(vec3(1.5 - abs(4.0 * t), 1.5 - abs(4.0 * t - 2.0), 1.5 - abs(4.0 * t - 4.0)), 0.0, 1.0), 1.0);
#else
#if COLOR_SOURCE == 1
  vec3 base = v_color;
#elif COLOR_SOURCE == 2
  vec3 base = texture(u_texture, vec2(v_uv.x, 1.0 - v_uv.y)).rgb;
#else
  vec3 base = u_color;
#endif
#if SHADING == 0
  vec3 rgb = base;
#else
  vec3 n = v_normal;
  float len = length(n);
  // Degenerate normals (zero-area triangles) would give NaN; treat them as facing the camera.
  n = len > 1e-12 ? n / len : vec3(0.0, 0.0, 1.0);
  if (u_two_sided && !gl_FrontFacing) n = -n;
  vec3 l = -u_light_direction;
  float lambert = max(dot(n, l), 0.0);
  vec3 rgb = base * (u_ambient + u_diffuse * lambert);
#if SHADING == 2
  vec3 v = normalize(-v_eye_position);
  vec3 r = reflect(-l, n);
  rgb += vec3(lambert > 0.0 ? u_specular * pow(max(dot(r, v), 0.0), u_shininess) : 0.0);
#endif
#endif
  o_color = vec4(clamp(rgb, 0.0, 1.0), 1.0);
#endif
}
)";

const char* const kDepthFragmentShader = R"(#version 330 core
out vec4 o_color;
void main() { o_color = vec4(0.0); }
)";

const char* const kImageVertexShader = R"(#version 330 core
void main() {
  // One triangle covering the viewport; no vertex buffer needed.
  vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
  gl_Position = vec4(p, 0.0, 1.0);
}
)";

const char* const kImageCopyVertexShader = R"(#version 330 core
out vec2 v_uv;
void main() {
  vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
  // Image rows are top-down in the texture, window rows bottom-up: flip v.
  v_uv = vec2(0.5 * p.x + 0.5, 0.5 - 0.5 * p.y);
  gl_Position = vec4(p, 0.0, 1.0);
}
)";

const char* const kImageCopyFragmentShader = R"(#version 330 core
in vec2 v_uv;
uniform sampler2D u_image;
out vec4 o_color;
// Opaque: a BGRA camera image's alpha must not leak into RGBA readback.
void main() { o_color = vec4(texture(u_image, v_uv).rgb, 1.0); }
)";

const char* const kImageFragmentShader = R"(#version 330 core
uniform sampler2D u_image;
uniform sampler2D u_map;          // RG32F: output pixel -> source pixel, both OpenCV coordinates
uniform bool u_use_map;
uniform bool u_source_bottom_up;  // true for images GL rendered (row 0 at the bottom)
uniform vec2 u_output_size;
uniform vec2 u_source_size;
uniform vec4 u_outside;           // colour for output pixels whose source is outside the image
out vec4 o_color;
void main() {
  ivec2 texel = ivec2(int(gl_FragCoord.x), int(u_output_size.y) - 1 - int(gl_FragCoord.y));
  vec2 source;
  if (u_use_map) {
    source = texelFetch(u_map, texel, 0).xy;
  } else {
    // Same field of view at another resolution: pixel centres map to pixel centres.
    source = (vec2(texel) + 0.5) * u_source_size / u_output_size - 0.5;
  }
  if (any(lessThan(source, vec2(-0.5))) || any(greaterThan(source, u_source_size - 0.5))) {
    o_color = u_outside;
    return;
  }
  vec2 uv = (source + 0.5) / u_source_size;
  if (u_source_bottom_up) uv.y = 1.0 - uv.y;
  o_color = texture(u_image, uv);
}
)";

// SAMPLES is defined before this text, so the loop unrolls. The content was cleared to
// transparent black and drawn opaque, so the mean of the samples is the colour premultiplied by
// coverage; blended with (ONE, ONE_MINUS_SRC_ALPHA) over the background it gives what resolving
// samples that each hold either the content or the background would.
const char* const kResolveFragmentShaderBody = R"(
uniform sampler2DMS u_content;
out vec4 o_color;
void main() {
  ivec2 texel = ivec2(gl_FragCoord.xy);
  vec4 sum = vec4(0.0);
  for (int i = 0; i < SAMPLES; ++i) sum += texelFetch(u_content, texel, i);
  o_color = sum * (1.0 / float(SAMPLES));
}
)";

std::string resolve_fragment_shader(int samples) {
  return "#version 330 core\n#define SAMPLES " + std::to_string(samples) + "\n" + kResolveFragmentShaderBody;
}

std::string mesh_fragment_shader(int shading, int color_source) {
  return "#version 330 core\n#define SHADING " + std::to_string(shading) + "\n#define COLOR_SOURCE " +
         std::to_string(color_source) + "\n" + kMeshFragmentShaderBody;
}

}  // namespace gridlight::detail
