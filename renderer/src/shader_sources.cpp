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

const char* const kMeshFragmentShader = R"(#version 330 core
in vec3 v_eye_position;
in vec3 v_normal;
in vec3 v_color;
in vec2 v_uv;
uniform int u_color_source;       // 0 uniform, 1 vertex, 2 texture
uniform vec3 u_color;             // RGB 0..1
uniform sampler2D u_texture;      // rows top-down, so OBJ's bottom-up v is flipped
uniform int u_shading;            // 0 unlit, 1 Lambert, 2 Phong, 3 depth colour
uniform vec3 u_light_direction;   // eye space, the direction light travels, unit length
uniform float u_ambient;
uniform float u_diffuse;
uniform float u_specular;
uniform float u_shininess;
uniform bool u_two_sided;
uniform vec2 u_depth_range;       // eye distances mapped to red .. blue for u_shading 3
out vec4 o_color;

vec3 depth_colour(float t) {
  // Red (near) through yellow, green, cyan to blue (far): easy to read on any background.
  t = clamp(t, 0.0, 1.0);
  return clamp(vec3(1.5 - abs(4.0 * t), 1.5 - abs(4.0 * t - 2.0), 1.5 - abs(4.0 * t - 4.0)), 0.0, 1.0);
}

void main() {
  if (u_shading == 3) {
    float d = -v_eye_position.z;
    o_color = vec4(depth_colour((d - u_depth_range.x) / max(u_depth_range.y - u_depth_range.x, 1e-9)), 1.0);
    return;
  }
  vec3 base = u_color;
  if (u_color_source == 1) base = v_color;
  else if (u_color_source == 2) base = texture(u_texture, vec2(v_uv.x, 1.0 - v_uv.y)).rgb;
  vec3 rgb = base;
  if (u_shading != 0) {
    vec3 n = v_normal;
    float len = length(n);
    // Degenerate normals (zero-area triangles) would give NaN; treat them as facing the camera.
    n = len > 1e-12 ? n / len : vec3(0.0, 0.0, 1.0);
    if (u_two_sided && !gl_FrontFacing) n = -n;
    vec3 l = -u_light_direction;
    float lambert = max(dot(n, l), 0.0);
    rgb = base * (u_ambient + u_diffuse * lambert);
    if (u_shading == 2 && lambert > 0.0) {
      vec3 v = normalize(-v_eye_position);
      vec3 r = reflect(-l, n);
      rgb += vec3(u_specular * pow(max(dot(r, v), 0.0), u_shininess));
    }
  }
  o_color = vec4(clamp(rgb, 0.0, 1.0), 1.0);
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

}  // namespace gridlight::detail
