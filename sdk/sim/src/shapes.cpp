#include <cmath>

#include "gridlight/core/error.hpp"
#include "gridlight/sim/virtual_rig.hpp"

namespace gridlight::sim {
namespace {

constexpr float kPi = 3.14159265358979f;

void require_positive(float v, const char* what) {
  if (!(v > 0) || !std::isfinite(v)) throw InvalidArgument(std::string("shape: ") + what + " must be positive");
}

// A (cols+1) x (rows+1) vertex grid from a parametric surface; triangles wound so that the
// surface normal is `normal_sign` times (dP/du x dP/dv).
template <typename Surface>
TriangleMesh grid_mesh(int cols, int rows, Surface surface) {
  TriangleMesh m;
  for (int j = 0; j <= rows; ++j) {
    for (int i = 0; i <= cols; ++i) {
      const float u = static_cast<float>(i) / cols, v = static_cast<float>(j) / rows;
      m.vertices.push_back(surface(u, v));
      m.uvs.push_back({u, 1.0f - v});
    }
  }
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < cols; ++i) {
      const int a = j * (cols + 1) + i, b = a + 1, c = a + cols + 1, d = c + 1;
      m.triangles.push_back({a, b, d});
      m.triangles.push_back({a, d, c});
    }
  }
  m.compute_normals();
  return m;
}

}  // namespace

TriangleMesh make_plane(float width, float height, int cells_x, int cells_y) {
  require_positive(width, "plane width");
  require_positive(height, "plane height");
  if (cells_x < 1 || cells_y < 1) throw InvalidArgument("shape: plane cells must be >= 1");
  // u runs along +x, v along +y (image-like, y down): (dP/du x dP/dv) = +z, away from a camera
  // looking down +z, so flip the winding to face it.
  TriangleMesh m = grid_mesh(cells_x, cells_y, [&](float u, float v) {
    return cv::Vec3f((u - 0.5f) * width, (v - 0.5f) * height, 0.0f);
  });
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  m.compute_normals();
  return m;
}

TriangleMesh make_box(float sx, float sy, float sz) {
  require_positive(sx, "box size x");
  require_positive(sy, "box size y");
  require_positive(sz, "box size z");
  TriangleMesh m;
  const cv::Vec3f h(sx / 2, sy / 2, sz / 2);
  // Six faces, each with its own vertices so that normals and uvs are per face.
  const cv::Vec3f n[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (const auto& normal : n) {
    // Two axes spanning the face, chosen so that a x b = normal (counter-clockwise from outside).
    cv::Vec3f a = std::abs(normal[1]) > 0.5f ? cv::Vec3f(0, 0, 1) : cv::Vec3f(0, 1, 0);
    cv::Vec3f b = normal.cross(a);
    a = b.cross(normal);
    const int base = static_cast<int>(m.vertices.size());
    const float uv[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (int k = 0; k < 4; ++k) {
      const float su = uv[k][0] * 2 - 1, sv = uv[k][1] * 2 - 1;
      const cv::Vec3f p = normal + su * a + sv * b;
      m.vertices.push_back({p[0] * h[0], p[1] * h[1], p[2] * h[2]});
      m.normals.push_back(normal);
      m.uvs.push_back({uv[k][0], uv[k][1]});
    }
    m.triangles.push_back({base, base + 1, base + 2});
    m.triangles.push_back({base, base + 2, base + 3});
  }
  return m;
}

TriangleMesh make_sphere(float radius, int segments, int rings) {
  require_positive(radius, "sphere radius");
  if (segments < 3 || rings < 2) throw InvalidArgument("shape: sphere needs >= 3 segments and >= 2 rings");
  return grid_mesh(segments, rings, [&](float u, float v) {
    const float phi = u * 2 * kPi, theta = v * kPi;
    return cv::Vec3f(radius * std::sin(theta) * std::cos(phi), -radius * std::cos(theta),
                     radius * std::sin(theta) * std::sin(phi));
  });
}

TriangleMesh make_cylinder(float radius, float height, int segments) {
  require_positive(radius, "cylinder radius");
  require_positive(height, "cylinder height");
  if (segments < 3) throw InvalidArgument("shape: cylinder needs >= 3 segments");
  return grid_mesh(segments, 1, [&](float u, float v) {
    const float phi = u * 2 * kPi;
    return cv::Vec3f(radius * std::cos(phi), (v - 0.5f) * height, radius * std::sin(phi));
  });
}

}  // namespace gridlight::sim
