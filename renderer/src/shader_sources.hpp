#pragma once
// GLSL 3.30 core sources, kept together so the uniform names the passes look up are in one place.

#include <string>

namespace gridlight::detail {

// Content meshes (and the occluder): eye-space lighting, colour from uniform, vertex or texture.
// The fragment body has no #version line: mesh_fragment_shader() prefixes it with the variant's
// SHADING (0 unlit, 1 Lambert, 2 Phong, 3 colour by depth) and COLOR_SOURCE (0 uniform, 1 vertex,
// 2 texture).
extern const char* const kMeshVertexShader;
extern const char* const kMeshFragmentShaderBody;
std::string mesh_fragment_shader(int shading, int color_source);
// Depth-only pass for the occluder: no colour is written (colour mask off), only depth.
extern const char* const kDepthFragmentShader;
// A full-screen triangle that samples an image through an optional per-pixel map; used for the
// background (scaled or undistorted) and for warping pinhole content into the distorted frame.
extern const char* const kImageVertexShader;
extern const char* const kImageFragmentShader;
// The common case, the background at the same field of view with no map: a plain textured
// triangle, which llvmpipe rasterises much faster than the general shader.
extern const char* const kImageCopyVertexShader;
extern const char* const kImageCopyFragmentShader;
// Resolves multisampled content (drawn over transparent black) to premultiplied RGBA at the
// fragment's own pixel, for blending over the background; with kImageVertexShader.
extern const char* const kResolveFragmentShaderBody;
std::string resolve_fragment_shader(int samples);

}  // namespace gridlight::detail
