#include "visibility_buffer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gridlight::sim {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Möller-Trumbore with an unnormalised direction (x, y, 1) from the origin.
bool ray_triangle(const cv::Vec3f& d, const cv::Vec3f& a, const cv::Vec3f& b, const cv::Vec3f& c, RayHit& hit) {
  const cv::Vec3f e1 = b - a, e2 = c - a;
  const cv::Vec3f p = d.cross(e2);
  const float det = e1.dot(p);
  if (std::abs(det) < 1e-12f) return false;
  const float inv = 1.0f / det;
  const cv::Vec3f s = -a;
  const float u = s.dot(p) * inv;
  // A small tolerance keeps rays that graze a shared edge from slipping between two triangles.
  const float eps = 1e-5f;
  if (u < -eps || u > 1 + eps) return false;
  const cv::Vec3f q = s.cross(e1);
  const float v = d.dot(q) * inv;
  if (v < -eps || u + v > 1 + eps) return false;
  const float t = e2.dot(q) * inv;
  if (t <= 0) return false;
  hit.t = t;
  hit.u = u;
  hit.v = v;
  return true;
}

}  // namespace

VisibilityBuffer::VisibilityBuffer(double x0, double x1, double y0, double y1, double pixels_per_unit)
    : x0_(x0), y0_(y0), scale_(pixels_per_unit) {
  width_ = std::max(1, static_cast<int>(std::ceil((x1 - x0) * scale_)) + 1);
  height_ = std::max(1, static_cast<int>(std::ceil((y1 - y0) * scale_)) + 1);
  ids_.assign(static_cast<size_t>(width_) * height_, -1);
  depth_.assign(ids_.size(), kInf);
}

void VisibilityBuffer::rasterize(const DeviceTriangles& tris, float near) {
  const size_t n = tris.a.size();
  for (size_t i = 0; i < n; ++i) {
    const cv::Vec3f* v[3] = {&tris.a[i], &tris.b[i], &tris.c[i]};
    if ((*v[0])[2] < near || (*v[1])[2] < near || (*v[2])[2] < near) continue;
    float px[3], py[3], iz[3];
    for (int k = 0; k < 3; ++k) {
      iz[k] = 1.0f / (*v[k])[2];
      px[k] = static_cast<float>(((*v[k])[0] * iz[k] - x0_) * scale_);
      py[k] = static_cast<float>(((*v[k])[1] * iz[k] - y0_) * scale_);
    }
    const float area = (px[1] - px[0]) * (py[2] - py[0]) - (px[2] - px[0]) * (py[1] - py[0]);
    if (std::abs(area) < 1e-12f) continue;
    // Conservative coverage: one pixel of padding so that exact ray tests near edges still see
    // the triangle among the neighbours (intersect() searches 3x3).
    const int xmin = std::max(0, static_cast<int>(std::floor(std::min({px[0], px[1], px[2]}))));
    const int xmax = std::min(width_ - 1, static_cast<int>(std::ceil(std::max({px[0], px[1], px[2]}))));
    const int ymin = std::max(0, static_cast<int>(std::floor(std::min({py[0], py[1], py[2]}))));
    const int ymax = std::min(height_ - 1, static_cast<int>(std::ceil(std::max({py[0], py[1], py[2]}))));
    if (xmin > xmax || ymin > ymax) continue;
    const float inv_area = 1.0f / area;
    for (int y = ymin; y <= ymax; ++y) {
      const float sy = static_cast<float>(y);
      for (int x = xmin; x <= xmax; ++x) {
        const float sx = static_cast<float>(x);
        float w0 = ((px[1] - sx) * (py[2] - sy) - (px[2] - sx) * (py[1] - sy)) * inv_area;
        float w1 = ((px[2] - sx) * (py[0] - sy) - (px[0] - sx) * (py[2] - sy)) * inv_area;
        float w2 = 1.0f - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const float z = 1.0f / (w0 * iz[0] + w1 * iz[1] + w2 * iz[2]);
        const size_t idx = static_cast<size_t>(y) * width_ + x;
        if (z < depth_[idx]) {
          depth_[idx] = z;
          ids_[idx] = static_cast<int>(i);
        }
      }
    }
  }
}

RayHit VisibilityBuffer::intersect(const DeviceTriangles& tris, float x, float y) const {
  RayHit best;
  best.t = kInf;
  const float fx = static_cast<float>((x - x0_) * scale_), fy = static_cast<float>((y - y0_) * scale_);
  const int cx = static_cast<int>(std::lround(fx)), cy = static_cast<int>(std::lround(fy));
  const cv::Vec3f d(x, y, 1.0f);
  int tried[25];
  int ntried = 0;
  // The centre pixel first: it nearly always holds the answer; neighbours cover edges and
  // triangles too small to own a buffer pixel of their own.
  for (int ring = 0; ring < 3; ++ring) {
    if (ring == 2 && best.triangle >= 0) break;
    for (int dy = -ring; dy <= ring; ++dy) {
      for (int dx = -ring; dx <= ring; ++dx) {
        if (std::max(std::abs(dx), std::abs(dy)) != ring) continue;
        const int px = cx + dx, py = cy + dy;
        if (px < 0 || py < 0 || px >= width_ || py >= height_) continue;
        const int id = ids_[static_cast<size_t>(py) * width_ + px];
        if (id < 0 || std::find(tried, tried + ntried, id) != tried + ntried) continue;
        tried[ntried++] = id;
        RayHit h;
        if (ray_triangle(d, tris.a[id], tris.b[id], tris.c[id], h) && h.t < best.t) {
          h.triangle = id;
          best = h;
        }
      }
    }
    if (best.triangle >= 0 && ring == 0) {
      // Accept the centre's hit unless a neighbour holds a nearer surface (silhouette edges).
      bool nearer_neighbour = false;
      for (int dy = -1; dy <= 1 && !nearer_neighbour; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int px = cx + dx, py = cy + dy;
          if (px < 0 || py < 0 || px >= width_ || py >= height_) continue;
          if (depth_[static_cast<size_t>(py) * width_ + px] < best.t * 0.999f) {
            nearer_neighbour = true;
            break;
          }
        }
      }
      if (!nearer_neighbour) return best;
    }
  }
  return best;
}

float VisibilityBuffer::farthest_depth_near(float x, float y) const {
  const int cx = static_cast<int>(std::lround((x - x0_) * scale_));
  const int cy = static_cast<int>(std::lround((y - y0_) * scale_));
  float farthest = -kInf;
  for (int py = cy - 1; py <= cy + 1; ++py) {
    for (int px = cx - 1; px <= cx + 1; ++px) {
      if (px < 0 || py < 0 || px >= width_ || py >= height_) continue;
      const float d = depth_[static_cast<size_t>(py) * width_ + px];
      if (d < kInf) farthest = std::max(farthest, d);
    }
  }
  return farthest;
}

}  // namespace gridlight::sim
