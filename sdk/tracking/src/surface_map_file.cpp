// Map files. Everything read is validated before a SurfaceMap is returned: a truncated or edited
// file must fail with the key that is wrong, not crash the tracker frames later.
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>

#include "gridlight/core/error.hpp"
#include "gridlight/tracking/surface_map.hpp"

namespace gridlight {
namespace fs = std::filesystem;

namespace {

constexpr const char* kFormat = "gridlight-surface-map";
constexpr int kKeypointFields = 7;  // x, y, size, angle, response, octave, class_id
constexpr int kPatchFields = 8;     // reference x, y; point x, y, z; normal x, y, z

cv::Mat keypoints_to_mat(const std::vector<cv::KeyPoint>& kps) {
  cv::Mat m(static_cast<int>(kps.size()), kKeypointFields, CV_32F);
  for (int i = 0; i < m.rows; ++i) {
    const cv::KeyPoint& k = kps[i];
    float* r = m.ptr<float>(i);
    r[0] = k.pt.x, r[1] = k.pt.y, r[2] = k.size, r[3] = k.angle, r[4] = k.response;
    r[5] = static_cast<float>(k.octave), r[6] = static_cast<float>(k.class_id);
  }
  return m;
}

class Reader {
 public:
  Reader(const cv::FileStorage& fs, std::string path) : fs_(fs), path_(std::move(path)) {}

  cv::FileNode node(const std::string& key) const {
    cv::FileNode n = fs_[key];
    if (n.empty()) fail(key, "is missing");
    return n;
  }
  std::string text(const std::string& key) const {
    cv::FileNode n = node(key);
    if (!n.isString()) fail(key, "must be a string");
    return n.string();
  }
  double number(const std::string& key) const {
    cv::FileNode n = node(key);
    if (!n.isReal() && !n.isInt()) fail(key, "must be a number");
    const double v = n.real();
    if (!std::isfinite(v)) fail(key, "must be finite");
    return v;
  }
  cv::Mat matrix(const std::string& key) const {
    cv::FileNode n = node(key);
    if (!n.isMap()) fail(key, "must be a matrix");
    cv::Mat m;
    try {
      n >> m;
    } catch (const cv::Exception&) {
      fail(key, "is not a readable matrix");
    }
    return m;
  }
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw FileError(path_, key, problem);
  }

 private:
  const cv::FileStorage& fs_;
  std::string path_;
};

SurfaceMap read_map(const cv::FileStorage& fs, const std::string& path) {
  const Reader in(fs, path);
  if (in.text("format") != kFormat) in.fail("format", std::string("must be '") + kFormat + "'");
  const double version = in.number("version");
  if (version != kSurfaceMapFormatVersion && version != 1) {
    in.fail("version", "is " + std::to_string(version) + "; this build reads versions 1 to " +
                           std::to_string(kSurfaceMapFormatVersion));
  }
  SurfaceMap map;
  map.units = in.text("units");
  map.detector = in.text("detector");
  map.camera.image_size = {static_cast<int>(in.number("camera_width")), static_cast<int>(in.number("camera_height"))};
  map.camera.fx = in.number("fx");
  map.camera.fy = in.number("fy");
  map.camera.cx = in.number("cx");
  map.camera.cy = in.number("cy");
  const cv::Mat dist = in.matrix("distortion");
  if (!dist.empty()) {
    if (dist.type() != CV_64F || (dist.rows != 1 && dist.cols != 1)) in.fail("distortion", "must be a CV_64F vector");
    map.camera.distortion.assign(dist.ptr<double>(), dist.ptr<double>() + dist.total());
  }
  try {
    map.camera.check("camera");
  } catch (const InvalidArgument& e) {
    in.fail("camera", e.what());
  }

  const cv::Mat kps = in.matrix("keypoints");
  if (kps.type() != CV_32F || kps.cols != kKeypointFields) in.fail("keypoints", "must be an N x 7 CV_32F matrix");
  const cv::Mat points = in.matrix("points");
  if (points.type() != CV_32F || points.cols != 3) in.fail("points", "must be an N x 3 CV_32F matrix");
  map.descriptors = in.matrix("descriptors");
  if (map.descriptors.type() != CV_32F && map.descriptors.type() != CV_8U) {
    in.fail("descriptors", "must be CV_32F or CV_8U");
  }
  if (kps.rows != points.rows || kps.rows != map.descriptors.rows) {
    in.fail("points", "keypoints (" + std::to_string(kps.rows) + "), descriptors (" +
                          std::to_string(map.descriptors.rows) + ") and points (" + std::to_string(points.rows) +
                          ") must have the same count");
  }
  if (!cv::checkRange(kps) || !cv::checkRange(points) ||
      (map.descriptors.type() == CV_32F && !cv::checkRange(map.descriptors))) {
    in.fail("points", "keypoints, points and descriptors must be finite");
  }
  for (int i = 0; i < kps.rows; ++i) {
    const float* r = kps.ptr<float>(i);
    map.keypoints.emplace_back(cv::Point2f(r[0], r[1]), r[2], r[3], r[4], static_cast<int>(r[5]),
                               static_cast<int>(r[6]));
    const float* p = points.ptr<float>(i);
    if (!(p[2] > 0)) in.fail("points", "point " + std::to_string(i) + " is not in front of the scan camera");
    map.points.emplace_back(p[0], p[1], p[2]);
  }
  const cv::Mat png = in.matrix("reference_png");
  if (png.type() != CV_8U || png.empty()) in.fail("reference_png", "must be a non-empty CV_8U byte array");
  map.reference = cv::imdecode(png, cv::IMREAD_GRAYSCALE);
  if (map.reference.empty()) in.fail("reference_png", "is not a decodable PNG");
  if (map.reference.size() != map.camera.image_size) in.fail("reference_png", "is not camera-sized");
  // Version 1 has no appearance patches: its poses are not checked for appearance.
  if (version >= 2) {
    const double count = in.number("patch_count");
    if (!(count >= 0 && count <= 1e6 && count == std::floor(count))) in.fail("patch_count", "must be a count");
    if (count > 0) {
      const cv::Mat patches = in.matrix("patches");
      if (patches.type() != CV_32F || patches.cols != kPatchFields || patches.rows != static_cast<int>(count)) {
        in.fail("patches", "must be a patch_count x 8 CV_32F matrix");
      }
      if (!cv::checkRange(patches)) in.fail("patches", "must be finite");
      for (int i = 0; i < patches.rows; ++i) {
        const float* r = patches.ptr<float>(i);
        AppearancePatch p;
        p.reference_px = {r[0], r[1]};
        p.point = {r[2], r[3], r[4]};
        p.normal = {r[5], r[6], r[7]};
        const std::string which = "patch " + std::to_string(i);
        if (!(p.reference_px.x >= 0 && p.reference_px.y >= 0 && p.reference_px.x < map.camera.image_size.width &&
              p.reference_px.y < map.camera.image_size.height)) {
          in.fail("patches", which + " lies outside the reference image");
        }
        if (!(p.point.z > 0)) in.fail("patches", which + " is not in front of the scan camera");
        if (!(std::abs(cv::norm(p.normal) - 1.0) < 1e-3)) in.fail("patches", which + " has no unit normal");
        map.patches.push_back(p);
      }
    }
  }
  return map;
}

}  // namespace

void save_surface_map(const std::string& path, const SurfaceMap& map) {
  map.check();
  std::vector<uchar> png;
  if (!map.reference.empty() && !cv::imencode(".png", map.reference, png)) {
    throw FileError(path, "reference_png", "cannot be encoded");
  }
  if (png.empty()) throw FileError(path, "reference_png", "the map has no reference image");
  const fs::path target(path);
  // Keep the extension(s): FileStorage picks YAML/XML/JSON (and gzip) from them.
  const fs::path tmp = target.parent_path() / (".tmp-" + target.filename().string());
  try {
    cv::FileStorage out(tmp.string(), cv::FileStorage::WRITE);
    if (!out.isOpened()) throw FileError(path, "", "cannot be opened for writing");
    out << "format" << kFormat << "version" << kSurfaceMapFormatVersion;
    out << "units" << map.units << "detector" << map.detector;
    out << "camera_width" << map.camera.image_size.width << "camera_height" << map.camera.image_size.height;
    out << "fx" << map.camera.fx << "fy" << map.camera.fy << "cx" << map.camera.cx << "cy" << map.camera.cy;
    out << "distortion" << cv::Mat(map.camera.distortion, true).reshape(1, 1);
    out << "keypoints" << keypoints_to_mat(map.keypoints);
    out << "points" << cv::Mat(map.points, true).reshape(1, static_cast<int>(map.points.size()));
    out << "descriptors" << map.descriptors;
    out << "reference_png" << cv::Mat(png, true).reshape(1, 1);
    out << "patch_count" << static_cast<int>(map.patches.size());
    if (!map.patches.empty()) {
      cv::Mat patches(static_cast<int>(map.patches.size()), kPatchFields, CV_32F);
      for (int i = 0; i < patches.rows; ++i) {
        const AppearancePatch& p = map.patches[i];
        float* r = patches.ptr<float>(i);
        r[0] = p.reference_px.x, r[1] = p.reference_px.y;
        r[2] = p.point.x, r[3] = p.point.y, r[4] = p.point.z;
        r[5] = p.normal[0], r[6] = p.normal[1], r[7] = p.normal[2];
      }
      out << "patches" << patches;
    }
    out.release();
  } catch (const cv::Exception& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw FileError(path, "", std::string("cannot be written: ") + e.what());
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw FileError(path, "", "cannot be written (rename failed)");
  }
}

SurfaceMap load_surface_map(const std::string& path) {
  if (!fs::exists(path)) throw FileError(path, "", "does not exist");
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) throw FileError(path, "", "cannot be parsed as a map file");
  } catch (const cv::Exception&) {
    throw FileError(path, "", "cannot be parsed as a map file (corrupt or truncated)");
  }
  try {
    return read_map(fs, path);
  } catch (const cv::Exception& e) {
    throw FileError(path, "", std::string("is corrupt: ") + e.what());
  }
}

}  // namespace gridlight
