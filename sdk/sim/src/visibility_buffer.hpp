#pragma once
// A pinhole "visibility buffer": the id of the nearest triangle at each pixel of an ideal
// (undistorted) image. Distortion is handled outside: a ray's undistorted normalized coordinates
// address the buffer, and the exact hit is recomputed with a ray-triangle test, so positions are
// not quantised by the buffer's resolution.

#include <opencv2/core.hpp>

#include <vector>

namespace gridlight::sim {

// All scene triangles in one device frame (camera or projector), flattened.
struct DeviceTriangles {
  std::vector<cv::Vec3f> a, b, c;  // vertices in the device frame
  std::vector<int> object;         // owning object per triangle
  std::vector<int> local;          // triangle index within its object's mesh
};

struct RayHit {
  int triangle = -1;  // index into DeviceTriangles
  float t = 0;        // distance along the (unnormalised) ray (x, y, 1): t == depth Z
  float u = 0, v = 0; // barycentric weights of b and c
};

class VisibilityBuffer {
 public:
  // Covers normalized coordinates [x0, x1] x [y0, y1] at `pixels_per_unit` pixels per normalized
  // unit; `near` clips triangles (any vertex closer is dropped: scenes keep well clear of it).
  VisibilityBuffer(double x0, double x1, double y0, double y1, double pixels_per_unit);

  void rasterize(const DeviceTriangles& tris, float near);
  // Nearest hit of the ray (x, y, 1) among the triangles seen around its buffer pixel.
  RayHit intersect(const DeviceTriangles& tris, float x, float y) const;
  // Largest surface depth among the 3x3 buffer pixels around (x, y); -inf where none. A point is
  // visible from the device when it is not behind all of them (used when no exact hit is found).
  float farthest_depth_near(float x, float y) const;

 private:
  double x0_, y0_, scale_;
  int width_, height_;
  std::vector<int> ids_;
  std::vector<float> depth_;
};

}  // namespace gridlight::sim
