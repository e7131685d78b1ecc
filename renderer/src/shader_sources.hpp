#pragma once
// GLSL 3.30 core sources, kept together so the uniform names the passes look up are in one place.

namespace gridlight::detail {

// Content meshes (and the occluder): eye-space lighting, colour from uniform, vertex or texture;
// u_shading: 0 unlit, 1 Lambert, 2 Phong, 3 colour by depth (occluder debug view).
extern const char* const kMeshVertexShader;
extern const char* const kMeshFragmentShader;
// Depth-only pass for the occluder: no colour is written (colour mask off), only depth.
extern const char* const kDepthFragmentShader;
// A full-screen triangle that samples an image through an optional per-pixel map; used for the
// background (scaled or undistorted) and for warping pinhole content into the distorted frame.
extern const char* const kImageVertexShader;
extern const char* const kImageFragmentShader;

}  // namespace gridlight::detail
