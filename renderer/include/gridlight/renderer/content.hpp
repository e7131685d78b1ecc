#pragma once
// What virtual content looks like: materials, lighting and the built-in shapes.
//
// Colours are BGR in 0..255, as everywhere else in Gridlight (OpenCV order). Content is opaque.

#include <opencv2/core.hpp>

#include <string>

#include "gridlight/mesh/triangle_mesh.hpp"

namespace gridlight {

enum class Shading {
  kUnlit,    // the colour as is (markers, axes)
  kLambert,  // ambient + diffuse
  kPhong,    // ambient + diffuse + specular highlight
};

enum class ColorSource {
  kAuto,     // texture if the mesh has UVs and a texture, else vertex colours if any, else uniform
  kUniform,  // Material::color for the whole mesh
  kVertex,   // the mesh's per-vertex colours (InvalidArgument if it has none)
  kTexture,  // Material::texture, or the mesh's texture_path (InvalidArgument/FileError if neither)
};

struct Material {
  Shading shading = Shading::kLambert;
  ColorSource color_source = ColorSource::kAuto;
  cv::Scalar color{200, 200, 200};  // BGR 0..255, used by kUniform (and kAuto without colours)
  cv::Mat texture;                  // CV_8UC3 BGR or CV_8UC4 BGRA; overrides the mesh's texture_path
  double specular = 0.4;            // Phong highlight strength, 0..1
  double shininess = 32.0;          // Phong exponent, > 0
  // Skip triangles seen from behind (TriangleMesh winding: counter-clockwise seen from outside).
  // Right for closed models and half the rasteriser work; turn off for open or badly wound
  // meshes (single-sided scans, planes seen from both sides).
  bool cull_back_faces = true;
  bool two_sided = true;            // with culling off: light back faces as seen from their side

  // Shorthands: a uniform colour (BGR) with the given shading; kAuto colour source, so a mesh's own
  // vertex colours or texture still win when it has them.
  static Material unlit(cv::Scalar bgr = cv::Scalar(255, 255, 255));
  static Material lambert(cv::Scalar bgr = cv::Scalar(200, 200, 200));
  static Material phong(cv::Scalar bgr = cv::Scalar(200, 200, 200));

  // Throws InvalidArgument naming the field out of range.
  void check() const;
};

// One directional light, given in the camera frame (OpenCV axes: x right, y down, z forward), so
// it moves with the camera like a head-lamp unless the caller updates it per frame.
struct Lighting {
  cv::Vec3d direction_in_camera{0.3, 0.5, 1.0};  // direction the light travels
  double ambient = 0.3;                           // 0..1
  double diffuse = 0.7;                           // 0..1

  void check() const;
};

// Built-in shapes as ordinary meshes with per-vertex colours and normals, in their own model
// frame. Sizes are in scene units.

// Three arrows along +x (red), +y (green), +z (blue) from the origin, `length` long.
TriangleMesh make_axes(double length = 1.0, double thickness_ratio = 0.04);
// An axis-aligned cube centred on the origin; each face has its own colour (+x red, -x cyan,
// +y green, -y magenta, +z blue, -z yellow), so orientation can be read from an image.
TriangleMesh make_cube(double side = 1.0);
// A flat grid of `cells` x `cells` squares in the z = 0 plane, centred on the origin, drawn as thin
// strips `line_width` wide in `color` (BGR), visible from both sides.
TriangleMesh make_grid(double size = 1.0, int cells = 10, double line_width = 0.01,
                       cv::Scalar color = cv::Scalar(255, 255, 255));
// A flat square in the z = 0 plane facing -z (towards a camera on the -z side), one colour.
// Used as a marker whose projected centroid is the projection of its centre.
TriangleMesh make_square(double side, cv::Scalar color);
// A UV sphere with about `triangles` triangles, radius 1 (benchmarks, test scenes).
TriangleMesh make_sphere(int triangles, cv::Scalar color = cv::Scalar(200, 200, 200));

}  // namespace gridlight
