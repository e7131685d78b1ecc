#include "gridlight/mesh/triangle_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "gridlight/core/error.hpp"

namespace gridlight {

void TriangleMesh::check() const {
  const size_t n = vertices.size();
  auto attribute = [n](size_t size, const char* name) {
    if (size != 0 && size != n) {
      throw InvalidArgument(std::string("mesh: ") + name + " has " + std::to_string(size) + " entries for " +
                            std::to_string(n) + " vertices");
    }
  };
  attribute(normals.size(), "normals");
  attribute(uvs.size(), "uvs");
  attribute(colors.size(), "colors");
  for (const auto& t : triangles) {
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || static_cast<size_t>(t[k]) >= n) {
        throw InvalidArgument("mesh: triangle index " + std::to_string(t[k]) + " out of range (" + std::to_string(n) +
                              " vertices)");
      }
    }
  }
  for (const auto& v : vertices) {
    if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) {
      throw InvalidArgument("mesh: non-finite vertex");
    }
  }
}

void TriangleMesh::bounds(cv::Vec3f& lo, cv::Vec3f& hi) const {
  const float inf = std::numeric_limits<float>::infinity();
  lo = {inf, inf, inf};
  hi = {-inf, -inf, -inf};
  for (const auto& v : vertices) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], v[k]);
      hi[k] = std::max(hi[k], v[k]);
    }
  }
}

void TriangleMesh::compute_normals() {
  normals.assign(vertices.size(), cv::Vec3f(0, 0, 0));
  for (const auto& t : triangles) {
    const cv::Vec3f n = (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]);
    for (int k = 0; k < 3; ++k) normals[t[k]] += n;  // cross product length = 2x area: area weighting
  }
  for (auto& n : normals) {
    const float len = static_cast<float>(cv::norm(n));
    n = len > 0 ? n / len : cv::Vec3f(0, 0, 1);
  }
}

void TriangleMesh::transform(const cv::Matx33f& R, const cv::Vec3f& t, float scale) {
  for (auto& v : vertices) v = scale * (R * v) + t;
  for (auto& n : normals) n = R * n;
}

}  // namespace gridlight
