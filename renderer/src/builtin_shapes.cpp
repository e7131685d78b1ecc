// Built-in shapes, generated as ordinary TriangleMeshes so they go through the same upload and
// shading as loaded models.

#include <algorithm>
#include <cmath>
#include <string>

#include "gridlight/core/error.hpp"
#include "gridlight/renderer/content.hpp"

namespace gridlight {
namespace {

cv::Vec3b bgr(const cv::Scalar& c) {
  return cv::Vec3b(cv::saturate_cast<uchar>(c[0]), cv::saturate_cast<uchar>(c[1]), cv::saturate_cast<uchar>(c[2]));
}

// p0..p3 counter-clockwise seen from the side `normal` points to.
void add_quad(TriangleMesh& m, const cv::Vec3f& p0, const cv::Vec3f& p1, const cv::Vec3f& p2, const cv::Vec3f& p3,
              const cv::Vec3f& normal, const cv::Vec3b& color) {
  const int base = static_cast<int>(m.vertices.size());
  for (const cv::Vec3f& p : {p0, p1, p2, p3}) {
    m.vertices.push_back(p);
    m.normals.push_back(normal);
    m.colors.push_back(color);
  }
  m.triangles.push_back({base, base + 1, base + 2});
  m.triangles.push_back({base, base + 2, base + 3});
}

void add_triangle(TriangleMesh& m, const cv::Vec3f& p0, const cv::Vec3f& p1, const cv::Vec3f& p2,
                  const cv::Vec3b& color) {
  cv::Vec3f n = (p1 - p0).cross(p2 - p0);
  n /= static_cast<float>(cv::norm(n));
  const int base = static_cast<int>(m.vertices.size());
  for (const cv::Vec3f& p : {p0, p1, p2}) {
    m.vertices.push_back(p);
    m.normals.push_back(n);
    m.colors.push_back(color);
  }
  m.triangles.push_back({base, base + 1, base + 2});
}

// An axis-aligned box; `face_colors` in the order +x, -x, +y, -y, +z, -z.
void add_box(TriangleMesh& m, const cv::Vec3f& lo, const cv::Vec3f& hi, const cv::Vec3b face_colors[6]) {
  const float x0 = lo[0], y0 = lo[1], z0 = lo[2], x1 = hi[0], y1 = hi[1], z1 = hi[2];
  add_quad(m, {x1, y0, z0}, {x1, y1, z0}, {x1, y1, z1}, {x1, y0, z1}, {1, 0, 0}, face_colors[0]);
  add_quad(m, {x0, y0, z0}, {x0, y0, z1}, {x0, y1, z1}, {x0, y1, z0}, {-1, 0, 0}, face_colors[1]);
  add_quad(m, {x0, y1, z0}, {x0, y1, z1}, {x1, y1, z1}, {x1, y1, z0}, {0, 1, 0}, face_colors[2]);
  add_quad(m, {x0, y0, z0}, {x1, y0, z0}, {x1, y0, z1}, {x0, y0, z1}, {0, -1, 0}, face_colors[3]);
  add_quad(m, {x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1}, {0, 0, 1}, face_colors[4]);
  add_quad(m, {x0, y0, z0}, {x0, y1, z0}, {x1, y1, z0}, {x1, y0, z0}, {0, 0, -1}, face_colors[5]);
}

void require_positive(double v, const char* what) {
  if (!std::isfinite(v) || v <= 0.0) throw InvalidArgument(std::string(what) + " must be a positive number");
}

}  // namespace

TriangleMesh make_axes(double length, double thickness_ratio) {
  require_positive(length, "axes length");
  require_positive(thickness_ratio, "axes thickness_ratio");
  TriangleMesh m;
  const float L = static_cast<float>(length), t = static_cast<float>(length * thickness_ratio / 2.0);
  const float shaft = 0.8f * L, head = 2.5f * t;
  const cv::Vec3b colors[3] = {{0, 0, 255}, {0, 255, 0}, {255, 0, 0}};  // BGR: x red, y green, z blue
  for (int axis = 0; axis < 3; ++axis) {
    // Build along x, then permute coordinates (x, y, z) -> axis order, which keeps handedness.
    auto place = [axis](float a, float b, float c) {
      cv::Vec3f p;
      p[axis] = a;
      p[(axis + 1) % 3] = b;
      p[(axis + 2) % 3] = c;
      return p;
    };
    const cv::Vec3b same[6] = {colors[axis], colors[axis], colors[axis], colors[axis], colors[axis], colors[axis]};
    cv::Vec3f lo = place(0, -t, -t), hi = place(shaft, t, t);
    add_box(m, lo, hi, same);
    const cv::Vec3f tip = place(L, 0, 0);
    const cv::Vec3f c[4] = {place(shaft, -head, -head), place(shaft, head, -head), place(shaft, head, head),
                            place(shaft, -head, head)};
    for (int k = 0; k < 4; ++k) add_triangle(m, c[k], c[(k + 1) % 4], tip, colors[axis]);
    add_quad(m, c[0], c[3], c[2], c[1], place(-1, 0, 0), colors[axis]);
  }
  return m;
}

TriangleMesh make_cube(double side) {
  require_positive(side, "cube side");
  TriangleMesh m;
  const float h = static_cast<float>(side / 2.0);
  // BGR: +x red, -x cyan, +y green, -y magenta, +z blue, -z yellow.
  const cv::Vec3b colors[6] = {{0, 0, 255}, {255, 255, 0}, {0, 255, 0}, {255, 0, 255}, {255, 0, 0}, {0, 255, 255}};
  add_box(m, {-h, -h, -h}, {h, h, h}, colors);
  return m;
}

TriangleMesh make_grid(double size, int cells, double line_width, cv::Scalar color) {
  require_positive(size, "grid size");
  require_positive(line_width, "grid line_width");
  if (cells < 1 || cells > 10000) throw InvalidArgument("grid cells must be in 1..10000");
  TriangleMesh m;
  const float h = static_cast<float>(size / 2.0), w = static_cast<float>(line_width / 2.0);
  const cv::Vec3b c = bgr(color);
  // Each strip twice, once per side, so the grid shows from above and below with back-face
  // culling on.
  for (int i = 0; i <= cells; ++i) {
    const float s = -h + static_cast<float>(size * i / cells);
    add_quad(m, {-h, s - w, 0}, {h, s - w, 0}, {h, s + w, 0}, {-h, s + w, 0}, {0, 0, 1}, c);
    add_quad(m, {-h, s - w, 0}, {-h, s + w, 0}, {h, s + w, 0}, {h, s - w, 0}, {0, 0, -1}, c);
    add_quad(m, {s - w, -h, 0}, {s + w, -h, 0}, {s + w, h, 0}, {s - w, h, 0}, {0, 0, 1}, c);
    add_quad(m, {s - w, -h, 0}, {s - w, h, 0}, {s + w, h, 0}, {s + w, -h, 0}, {0, 0, -1}, c);
  }
  return m;
}

TriangleMesh make_square(double side, cv::Scalar color) {
  require_positive(side, "square side");
  TriangleMesh m;
  const float h = static_cast<float>(side / 2.0);
  add_quad(m, {-h, -h, 0}, {-h, h, 0}, {h, h, 0}, {h, -h, 0}, {0, 0, -1}, bgr(color));
  return m;
}

TriangleMesh make_sphere(int triangles, cv::Scalar color) {
  if (triangles < 8 || triangles > 20000000) throw InvalidArgument("sphere triangles must be in 8..20000000");
  // 2 * slices * (stacks - 1) triangles with slices = 2 * stacks.
  const int stacks = std::max(2, static_cast<int>(std::lround(0.5 + std::sqrt(0.25 + triangles / 4.0))));
  const int slices = 2 * stacks;
  TriangleMesh m;
  const cv::Vec3b c = bgr(color);
  for (int i = 0; i <= stacks; ++i) {
    const double theta = CV_PI * i / stacks;
    for (int j = 0; j <= slices; ++j) {
      const double phi = 2.0 * CV_PI * j / slices;
      const cv::Vec3f p(static_cast<float>(std::sin(theta) * std::cos(phi)),
                        static_cast<float>(std::sin(theta) * std::sin(phi)), static_cast<float>(std::cos(theta)));
      m.vertices.push_back(p);
      m.normals.push_back(p);
      m.colors.push_back(c);
    }
  }
  const int row = slices + 1;
  for (int i = 0; i < stacks; ++i) {
    for (int j = 0; j < slices; ++j) {
      const int a = i * row + j, b = a + row, a1 = a + 1, b1 = b + 1;
      // Counter-clockwise from outside; the pole rows have one degenerate triangle each, skipped.
      if (i != 0) m.triangles.push_back({a, b, a1});
      if (i != stacks - 1) m.triangles.push_back({a1, b, b1});
    }
  }
  return m;
}

}  // namespace gridlight
