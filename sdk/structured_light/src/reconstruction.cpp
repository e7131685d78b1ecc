#include "gridlight/structured_light/reconstruction.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include "gridlight/core/error.hpp"
#include "gridlight/geometry/camera_model.hpp"

namespace gridlight {

void ReconstructionOptions::check() const {
  if (!(max_reprojection_px > 0.0)) throw InvalidArgument("ReconstructionOptions: max_reprojection_px must be > 0");
  if (!(max_depth_jump > 0.0 && max_depth_jump < 1.0))
    throw InvalidArgument("ReconstructionOptions: max_depth_jump must be in (0, 1)");
}

namespace {

// The point on the projector ray of `prj_px` whose camera image is closest to `cam_px`.
// The projector pixel of a node is exact (a stripe centre), the camera pixel is the measurement,
// so the depth is searched along the projector ray only; the midpoint method would also move the
// point sideways by half the rays' gap, i.e. turn camera noise across the epipolar line into
// surface noise. Starts from the midpoint; Gauss-Newton on the ray parameter.
cv::Point3d triangulate_on_projector_ray(const RigCalibration& rig, const cv::Point2d& cam_px, const cv::Point2d& prj_px,
                                         double& cam_error) {
  const cv::Point3d mid = triangulate(rig, cam_px, prj_px);
  const RigidTransform cam_from_prj = rig.prj_from_cam.inverse();
  const cv::Vec3d origin = cam_from_prj.t;
  const cv::Vec3d dir = cam_from_prj.R * unproject(rig.projector, prj_px);
  double s = (cv::Vec3d(mid) - origin).dot(dir);
  auto residual = [&](double param) {
    const cv::Vec3d p = origin + param * dir;
    const cv::Point2d px = project(rig.camera, cv::Point3d(p));
    return px - cam_px;
  };
  for (int iter = 0; iter < 4 && std::isfinite(s); ++iter) {
    const cv::Point2d r0 = residual(s);
    const double h = std::max(1e-3, 1e-6 * std::abs(s));
    const cv::Point2d j = (residual(s + h) - r0) * (1.0 / h);
    const double jj = j.dot(j);
    if (!(jj > 0)) break;
    const double step = -j.dot(r0) / jj;
    s += step;
    if (std::abs(step) < 1e-6 * std::max(1.0, std::abs(s))) break;
  }
  const cv::Point2d r = residual(s);
  cam_error = std::sqrt(r.dot(r));
  const cv::Vec3d p = origin + s * dir;
  return {p[0], p[1], p[2]};
}

void rasterise_inverse_depth(const cv::Point2d* px, const double* z, cv::Mat& depth) {
  const double x0 = std::min({px[0].x, px[1].x, px[2].x}), x1 = std::max({px[0].x, px[1].x, px[2].x});
  const double y0 = std::min({px[0].y, px[1].y, px[2].y}), y1 = std::max({px[0].y, px[1].y, px[2].y});
  const int xa = std::max(0, static_cast<int>(std::ceil(x0))), xb = std::min(depth.cols - 1, static_cast<int>(std::floor(x1)));
  const int ya = std::max(0, static_cast<int>(std::ceil(y0))), yb = std::min(depth.rows - 1, static_cast<int>(std::floor(y1)));
  const double det = (px[1].y - px[2].y) * (px[0].x - px[2].x) + (px[2].x - px[1].x) * (px[0].y - px[2].y);
  if (std::abs(det) < 1e-9) return;
  for (int y = ya; y <= yb; ++y) {
    float* row = depth.ptr<float>(y);
    for (int x = xa; x <= xb; ++x) {
      const double l0 = ((px[1].y - px[2].y) * (x - px[2].x) + (px[2].x - px[1].x) * (y - px[2].y)) / det;
      const double l1 = ((px[2].y - px[0].y) * (x - px[2].x) + (px[0].x - px[2].x) * (y - px[2].y)) / det;
      const double l2 = 1.0 - l0 - l1;
      if (l0 < -1e-9 || l1 < -1e-9 || l2 < -1e-9) continue;
      const double inv = l0 / z[0] + l1 / z[1] + l2 / z[2];
      if (inv > 0) row[x] = static_cast<float>(1.0 / inv);
    }
  }
}

}  // namespace

void reconstruct(const RigCalibration& rig, const ReconstructionOptions& options, ScanResult& result) {
  options.check();
  rig.check();
  StageTimer timer;
  ScanCounts& counts = result.counts;
  counts.triangulated = counts.rejected_reprojection = counts.triangles = 0;
  std::map<std::pair<int, int>, int> vertex_of;  // (col, row) -> mesh vertex
  TriangleMesh mesh;
  std::vector<const GridNode*> vertex_node;
  for (GridNode& node : result.nodes) {
    double cam_error = 0.0;
    const cv::Point3d p = triangulate_on_projector_ray(rig, node.cam_px, node.prj_px, cam_error);
    node.reprojection_px = cam_error;
    if (!std::isfinite(p.z) || p.z <= 0.0 || !(cam_error <= options.max_reprojection_px)) {
      node.point = {std::nan(""), std::nan(""), std::nan("")};
      ++counts.rejected_reprojection;
      continue;
    }
    node.point = p;
    ++counts.triangulated;
    vertex_of[{node.col, node.row}] = static_cast<int>(mesh.vertices.size());
    mesh.vertices.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z));
    vertex_node.push_back(&node);
  }
  counts.rejected += counts.rejected_reprojection;
  timer.lap(result.timings, "triangulate");

  auto find = [&](int col, int row) {
    auto it = vertex_of.find({col, row});
    return it == vertex_of.end() ? -1 : it->second;
  };
  auto add_triangle = [&](int a, int b, int c) {
    if (a < 0 || b < 0 || c < 0) return;
    const cv::Vec3f& pa = mesh.vertices[a];
    const cv::Vec3f& pb = mesh.vertices[b];
    const cv::Vec3f& pc = mesh.vertices[c];
    const float zmin = std::min({pa[2], pb[2], pc[2]}), zmax = std::max({pa[2], pb[2], pc[2]});
    const float zmean = (pa[2] + pb[2] + pc[2]) / 3.0f;
    if (zmax - zmin > options.max_depth_jump * zmean) return;  // an occlusion edge, not a surface
    // Counter-clockwise seen from the camera (the outside of a scanned surface).
    const cv::Vec3f n = (pb - pa).cross(pc - pa);
    if (n.dot(pa) > 0) std::swap(b, c);
    mesh.triangles.emplace_back(a, b, c);
  };
  for (const auto& [key, v00] : vertex_of) {
    const int col = key.first, row = key.second;
    const int v10 = find(col + 1, row), v01 = find(col, row + 1), v11 = find(col + 1, row + 1);
    add_triangle(v00, v10, v11);
    add_triangle(v00, v11, v01);
    if (v11 < 0) add_triangle(v00, v10, v01);  // a missing far corner still leaves one triangle
  }
  // Quads whose near corner is missing still give the triangle of the other three.
  for (const auto& [key, v10] : vertex_of) {
    const int col = key.first - 1, row = key.second;
    if (find(col, row) >= 0) continue;
    add_triangle(v10, find(col + 1, row + 1), find(col, row + 1));
  }
  if (!mesh.triangles.empty()) mesh.compute_normals();
  counts.triangles = static_cast<int>(mesh.triangles.size());
  timer.lap(result.timings, "mesh");

  if (options.depth_map && rig.camera.image_size.area() > 0) {
    result.depth = cv::Mat(rig.camera.image_size, CV_32F, cv::Scalar(0));
    for (const cv::Vec3i& t : mesh.triangles) {
      const cv::Point2d px[3] = {vertex_node[t[0]]->cam_px, vertex_node[t[1]]->cam_px, vertex_node[t[2]]->cam_px};
      const double z[3] = {mesh.vertices[t[0]][2], mesh.vertices[t[1]][2], mesh.vertices[t[2]][2]};
      rasterise_inverse_depth(px, z, result.depth);
    }
    timer.lap(result.timings, "depth_map");
  }
  result.mesh = std::move(mesh);
}

void save_scan_points_ply(const std::string& path, const ScanResult& result) {
  TriangleMesh cloud;
  for (const GridNode& n : result.nodes) {
    if (!n.has_point()) continue;
    cloud.vertices.emplace_back(static_cast<float>(n.point.x), static_cast<float>(n.point.y), static_cast<float>(n.point.z));
    const uchar g = cv::saturate_cast<uchar>(55 + 200 * n.confidence);
    cloud.colors.emplace_back(g, g, g);
  }
  save_ply(path, cloud);
}

void save_scan_mesh_ply(const std::string& path, const ScanResult& result) { save_ply(path, result.mesh); }

void save_scan_nodes_csv(const std::string& path, const ScanResult& result) {
  std::ofstream out(path);
  if (!out) throw FileError(path, "", "cannot be opened for writing");
  out << "cam_x,cam_y,col,row,prj_x,prj_y,x,y,z,confidence\n";
  char line[256];
  for (const GridNode& n : result.nodes) {
    std::snprintf(line, sizeof(line), "%.3f,%.3f,%d,%d,%.1f,%.1f,", n.cam_px.x, n.cam_px.y, n.col, n.row, n.prj_px.x,
                  n.prj_px.y);
    out << line;
    if (n.has_point()) {
      std::snprintf(line, sizeof(line), "%.4f,%.4f,%.4f,", n.point.x, n.point.y, n.point.z);
      out << line;
    } else {
      out << ",,,";
    }
    std::snprintf(line, sizeof(line), "%.3f\n", n.confidence);
    out << line;
  }
  out.flush();
  if (!out) throw FileError(path, "", "write failed");
}

}  // namespace gridlight
