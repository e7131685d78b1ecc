#include "gridlight/calibration/rig_file.hpp"

#include <opencv2/core.hpp>

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "gridlight/core/error.hpp"

namespace gridlight {
namespace {

namespace fs = std::filesystem;

// Rig files are small (the largest real one, rig-a's ProCamCalib file with its per-view data, is
// under 300 KB); anything far bigger is not a rig and is refused before it is read.
constexpr std::uintmax_t kMaxRigFileBytes = 16u << 20;

// cv::FileStorage's YAML parser (OpenCV 4.6) never returns on some malformed files: when the
// top-level map ends at a line indented less than its first key, what it does next depends on
// the bytes that follow, and for some ("%YAML:1.0\n  a: 1\n ncv-matrix\n", found by the rig-file
// fuzzer) it loops forever. Every rig file is a single block map, so YAML text that is not one
// (a dedent below the first key, a second document, a top-level sequence or flow collection) is
// refused here, before OpenCV sees it. XML and JSON text (first character '<' or '{') is left to
// OpenCV. The fuzzer found a second stall ("---L:/.0" taken as a document start, then "A---" and
// control bytes), so the check is a whitelist of what rig files hold, not a list of known traps:
// text only (no control bytes), a document marker alone on its line, and every line at the top
// level a "key:" line (values, nested maps and matrix data rows are indented deeper).
bool starts_with_key(const std::string& text, size_t at, size_t end) {
  size_t k = at;
  while (k < end && (std::isalnum(static_cast<unsigned char>(text[k])) || text[k] == '_' || text[k] == '-' ||
                     text[k] == '.')) {
    ++k;
  }
  if (k == at || !(std::isalpha(static_cast<unsigned char>(text[at])) || text[at] == '_')) return false;
  while (k < end && text[k] == ' ') ++k;
  return k < end && text[k] == ':' && (k + 1 == end || text[k + 1] == ' ' || text[k + 1] == '\r');
}

bool is_document_marker(const std::string& text, size_t at, size_t end) {
  if (end - at < 3 || text.compare(at, 3, "---") != 0) return false;
  const size_t rest = text.find_first_not_of(" \t\r", at + 3);
  return rest == std::string::npos || rest >= end || text[rest] == '#';
}

void check_yaml_structure(const std::string& text, const std::string& name) {
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) throw FileError(name, "", "no content");
  if (text[first] == '<' || text[first] == '{') return;
  for (size_t i = 0; i < text.size(); ++i) {
    const unsigned char b = static_cast<unsigned char>(text[i]);
    if ((b < 0x20 && b != '\n' && b != '\r' && b != '\t') || b == 0x7f) {
      throw FileError(name, "byte " + std::to_string(i), "a control character: a rig file is text");
    }
  }
  bool in_body = false, seen_start = false;
  size_t body_indent = 0;
  int line_number = 0;
  for (size_t start = 0; start < text.size();) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    ++line_number;
    size_t at = start;
    while (at < end && text[at] == ' ') ++at;
    const size_t indent = at - start;
    const size_t visible = text.find_first_not_of(" \t\r", at);
    const char c = at < end ? text[at] : '\n';
    const bool blank = visible == std::string::npos || visible >= end || text[visible] == '#';
    const auto where = [&] { return "line " + std::to_string(line_number); };
    const bool marker = end - at >= 3 && (text.compare(at, 3, "---") == 0 || text.compare(at, 3, "...") == 0);
    if (!blank) {
      if (!in_body) {
        if (c == '%') {
          // directives come before the first key
        } else if (is_document_marker(text, at, end) && !seen_start) {
          seen_start = true;
        } else if (starts_with_key(text, at, end)) {
          in_body = true;
          body_indent = indent;
        } else {
          throw FileError(name, where(), "a rig file is a map of keys; this line does not start one");
        }
      } else if (marker) {
        throw FileError(name, where(), "a rig file is a single YAML document ('---' or '...' after the first key)");
      } else if (indent < body_indent) {
        throw FileError(name, where(), "indented less than the first key (" + std::to_string(indent) + " < " +
                                           std::to_string(body_indent) + " spaces)");
      } else if (indent == body_indent && !starts_with_key(text, at, end)) {
        throw FileError(name, where(), "a top-level line that is not 'key: value'");
      }
    }
    start = end + 1;
  }
  if (!in_body) throw FileError(name, "", "no keys");
}

// The file's text, refused when it is too big to be a rig or is not a single YAML map.
void precheck_file(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t bytes = fs::file_size(path, ec);
  if (ec) throw FileError(path, "", "cannot be read (" + ec.message() + ")");
  if (bytes == 0) throw FileError(path, "", "file is empty");
  if (bytes > kMaxRigFileBytes) {
    throw FileError(path, "", std::to_string(bytes) + " bytes is too big for a rig file (at most " +
                                  std::to_string(kMaxRigFileBytes) + ")");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "", "cannot be opened");
  std::ostringstream text;
  text << in.rdbuf();
  check_yaml_structure(text.str(), path);
}

// Reads one file, or one in-memory text, with every failure turned into a FileError.
class Reader {
 public:
  Reader(const cv::FileStorage& fs, std::string name) : fs_(fs), name_(std::move(name)) {}

  const std::string& name() const { return name_; }
  cv::FileNode root() const { return fs_.root(); }

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw FileError(name_, key, problem);
  }

  cv::FileNode node(const cv::FileNode& parent, const std::string& key, const std::string& path) const {
    const cv::FileNode n = parent[key];
    if (n.empty() || n.isNone()) fail(path, "missing");
    return n;
  }

  cv::Mat matrix(const cv::FileNode& parent, const std::string& key, const std::string& path) const {
    const cv::FileNode n = node(parent, key, path);
    cv::Mat m;
    // cv::FileStorage allocates rows x cols before reading the data: a file claiming a giant
    // matrix must be refused before OpenCV tries (found by the rig-file fuzzer).
    if (n.isMap()) {
      const cv::FileNode rows = n["rows"], cols = n["cols"], data = n["data"];
      if (!rows.isInt() || !cols.isInt() || !data.isSeq()) fail(path, "not a matrix (needs rows, cols and data)");
      const int r = static_cast<int>(rows), c = static_cast<int>(cols);
      if (r < 1 || c < 1 || r > 64 || c > 64) fail(path, "matrix size " + std::to_string(r) + "x" + std::to_string(c) + " is not plausible for a rig");
      if (data.size() != static_cast<size_t>(r) * static_cast<size_t>(c)) fail(path, "matrix data has the wrong number of values");
    }
    try {
      if (n.isSeq()) {
        std::vector<double> v;
        n >> v;
        m = cv::Mat(v, true).reshape(1, 1);
      } else {
        n >> m;
      }
    } catch (const cv::Exception&) {
      fail(path, "not a matrix or a list of numbers");
    }
    if (m.empty()) fail(path, "not a matrix or a list of numbers");
    m.convertTo(m, CV_64F);
    for (auto it = m.begin<double>(); it != m.end<double>(); ++it) {
      if (!std::isfinite(*it)) fail(path, "contains a non-finite value");
    }
    return m;
  }

  cv::Matx33d matx33(const cv::FileNode& parent, const std::string& key, const std::string& path) const {
    const cv::Mat m = matrix(parent, key, path);
    if (m.total() != 9) fail(path, "expected a 3x3 matrix, got " + shape(m));
    return cv::Matx33d(m.reshape(1, 3));
  }

  cv::Vec3d vec3(const cv::FileNode& parent, const std::string& key, const std::string& path) const {
    const cv::Mat m = matrix(parent, key, path);
    if (m.total() != 3 || (m.rows != 1 && m.cols != 1)) fail(path, "expected 3 values, got " + shape(m));
    return {m.at<double>(0), m.at<double>(1), m.at<double>(2)};
  }

  std::vector<double> distortion(const cv::FileNode& parent, const std::string& key, const std::string& path) const {
    const cv::Mat m = matrix(parent, key, path);
    if (m.rows != 1 && m.cols != 1) fail(path, "expected a row or column of coefficients, got " + shape(m));
    const size_t n = m.total();
    if (n != 4 && n != 5 && n != 8 && n != 12) {
      fail(path, "expected 4, 5, 8 or 12 distortion coefficients, got " + std::to_string(n));
    }
    return std::vector<double>(m.begin<double>(), m.end<double>());
  }

  double number(const cv::FileNode& parent, const std::string& key, const std::string& path) const {
    const cv::FileNode n = node(parent, key, path);
    if (!n.isReal() && !n.isInt()) fail(path, "expected a number");
    const double v = static_cast<double>(n);
    if (!std::isfinite(v)) fail(path, "non-finite value");
    return v;
  }

  // A whole number within int range (casting a huge double to int is undefined behaviour).
  int integer(const cv::FileNode& parent, const std::string& key, const std::string& path) const {
    const double v = number(parent, key, path);
    if (v != std::floor(v) || v < -1e9 || v > 1e9) fail(path, "expected a whole number of plausible size");
    return static_cast<int>(v);
  }

  cv::Size size_of(const cv::FileNode& parent, const std::string& key, const std::string& path) const {
    const cv::Mat m = matrix(parent, key, path);
    if (m.total() != 2) fail(path, "expected [width, height], got " + shape(m));
    const double w = m.at<double>(0), h = m.at<double>(1);
    if (w < 1 || h < 1 || w > 1e6 || h > 1e6 || w != std::floor(w) || h != std::floor(h)) {
      fail(path, "image size must be positive integers up to 1000000");
    }
    return {static_cast<int>(w), static_cast<int>(h)};
  }

  static std::string shape(const cv::Mat& m) { return std::to_string(m.rows) + "x" + std::to_string(m.cols); }

 private:
  const cv::FileStorage& fs_;
  std::string name_;
};

CameraIntrinsics intrinsics_from_K(const Reader& r, const cv::Matx33d& K, const std::string& key) {
  if (K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1) {
    r.fail(key, "not an intrinsic matrix (expected [fx s cx; 0 fy cy; 0 0 1])");
  }
  if (std::abs(K(0, 1)) > 1e-9 * K(0, 0)) r.fail(key, "skew is not supported");
  CameraIntrinsics in;
  in.fx = K(0, 0);
  in.fy = K(1, 1);
  in.cx = K(0, 2);
  in.cy = K(1, 2);
  if (!(in.fx > 0) || !(in.fy > 0)) r.fail(key, "focal lengths must be positive");
  return in;
}

RigidTransform read_extrinsics(const Reader& r, const cv::FileNode& parent, const std::string& prefix) {
  RigidTransform T;
  T.R = r.matx33(parent, "R", prefix + "R");
  if (!is_rotation(T.R, 1e-5)) r.fail(prefix + "R", "not a rotation matrix (R^T R != I or det != 1)");
  T.t = r.vec3(parent, "T", prefix + "T");
  if (cv::norm(T.t) <= 0) r.fail(prefix + "T", "zero baseline");
  return T;
}

// Any remaining inconsistency (size missing, etc.) is reported against the file.
void finish(const Reader& r, RigCalibration& rig, const RigLoadOptions& options) {
  if (options.camera_size.area() > 0) rig.camera.image_size = options.camera_size;
  if (options.projector_size.area() > 0) rig.projector.image_size = options.projector_size;
  try {
    rig.check();
  } catch (const InvalidArgument& e) {
    r.fail("", e.what());
  }
}

LoadedRig read_gridlight(const Reader& r, const RigLoadOptions& options) {
  const cv::FileNode root = r.root();
  const double version = r.number(root, "version", "version");
  if (version != kGridlightRigFormatVersion) {
    // As written (%g), not cast to int: a version out of int's range made the cast undefined
    // (found by rig_file_fuzzer: "version": 777777777777.777777).
    r.fail("version", "unknown format version " + cv::format("%g", version) +
                          " (this build reads version " + std::to_string(kGridlightRigFormatVersion) + ")");
  }
  LoadedRig out;
  out.format = RigFileFormat::kGridlight;
  const cv::FileNode units = root["units"];
  if (!units.empty()) {
    if (!units.isString()) r.fail("units", "expected a string");
    out.rig.units = static_cast<std::string>(units);
  }
  for (const char* device : {"camera", "projector"}) {
    const cv::FileNode d = r.node(root, device, device);
    const std::string p = std::string(device) + ".";
    CameraIntrinsics in;
    in.image_size = {r.integer(d, "width", p + "width"), r.integer(d, "height", p + "height")};
    if (in.image_size.width < 1 || in.image_size.height < 1) r.fail(p + "width", "image size must be positive");
    in.fx = r.number(d, "fx", p + "fx");
    in.fy = r.number(d, "fy", p + "fy");
    if (!(in.fx > 0)) r.fail(p + "fx", "focal length must be positive");
    if (!(in.fy > 0)) r.fail(p + "fy", "focal length must be positive");
    in.cx = r.number(d, "cx", p + "cx");
    in.cy = r.number(d, "cy", p + "cy");
    if (!d["distortion"].empty()) in.distortion = r.distortion(d, "distortion", p + "distortion");
    (std::string(device) == "camera" ? out.rig.camera : out.rig.projector) = in;
  }
  out.rig.prj_from_cam = read_extrinsics(r, r.node(root, "prj_from_cam", "prj_from_cam"), "prj_from_cam.");
  finish(r, out.rig, options);
  out.description = r.name() + " (Gridlight rig v" + std::to_string(kGridlightRigFormatVersion) + ")";
  return out;
}

LoadedRig read_procamcalib(const Reader& r, const RigLoadOptions& options, const std::string& path) {
  const cv::FileNode root = r.root();
  LoadedRig out;
  out.format = RigFileFormat::kProCamCalib;
  out.rig.camera = intrinsics_from_K(r, r.matx33(root, "camK", "camK"), "camK");
  out.rig.camera.distortion = r.distortion(root, "camKc", "camKc");
  out.rig.projector = intrinsics_from_K(r, r.matx33(root, "prjK", "prjK"), "prjK");
  out.rig.projector.distortion = r.distortion(root, "prjKc", "prjKc");
  // 1-based pixel indices in the file: centre of the first pixel is (1,1) there, (0,0) here.
  out.rig.camera.cx -= 1.0;
  out.rig.camera.cy -= 1.0;
  out.rig.projector.cx -= 1.0;
  out.rig.projector.cy -= 1.0;
  out.rig.prj_from_cam = read_extrinsics(r, root, "");
  std::string sizes = "sizes from options";
  if (!root["camW"].empty() && !root["prjW"].empty()) {
    // Our own ProCamCalib output carries the sizes; the original tool's files do not.
    out.rig.camera.image_size = {r.integer(root, "camW", "camW"), r.integer(root, "camH", "camH")};
    out.rig.projector.image_size = {r.integer(root, "prjW", "prjW"), r.integer(root, "prjH", "prjH")};
    sizes = "sizes from the file";
  } else if (options.camera_size.area() == 0 || options.projector_size.area() == 0) {
    const fs::path info = path.empty() ? fs::path() : fs::path(path).parent_path() / "calib-info.yml";
    if (!info.empty() && fs::exists(info)) {
      precheck_file(info.string());
      cv::FileStorage fsi;
      try {
        fsi.open(info.string(), cv::FileStorage::READ);
      } catch (const cv::Exception&) {
      }
      if (!fsi.isOpened()) throw FileError(info.string(), "", "cannot be parsed");
      const Reader ri(fsi, info.string());
      out.rig.camera.image_size = {ri.integer(fsi.root(), "camW", "camW"),
                                   ri.integer(fsi.root(), "camH", "camH")};
      out.rig.projector.image_size = {ri.integer(fsi.root(), "prjW", "prjW"),
                                      ri.integer(fsi.root(), "prjH", "prjH")};
      sizes = "sizes from " + info.filename().string();
    } else {
      r.fail("", "ProCamCalib files carry no image sizes: pass them (e.g. --projector WxH) or put calib-info.yml beside it");
    }
  }
  finish(r, out.rig, options);
  out.description = r.name() + " (ProCamCalib, 1-based pixels converted to 0-based, " + sizes + ")";
  return out;
}

LoadedRig read_opencv_stereo(const Reader& r, const RigLoadOptions& options) {
  const cv::FileNode root = r.root();
  LoadedRig out;
  out.format = RigFileFormat::kOpenCvStereo;
  const std::string k1 = root["K1"].empty() ? "M1" : "K1";
  const std::string k2 = root["K2"].empty() ? "M2" : "K2";
  out.rig.camera = intrinsics_from_K(r, r.matx33(root, k1, k1), k1);
  out.rig.camera.distortion = r.distortion(root, "D1", "D1");
  out.rig.projector = intrinsics_from_K(r, r.matx33(root, k2, k2), k2);
  out.rig.projector.distortion = r.distortion(root, "D2", "D2");
  out.rig.prj_from_cam = read_extrinsics(r, root, "");
  if (!root["imageSize1"].empty()) out.rig.camera.image_size = r.size_of(root, "imageSize1", "imageSize1");
  if (!root["imageSize2"].empty()) out.rig.projector.image_size = r.size_of(root, "imageSize2", "imageSize2");
  if (out.rig.camera.image_size.area() == 0 && options.camera_size.area() == 0) r.fail("imageSize1", "missing");
  if (out.rig.projector.image_size.area() == 0 && options.projector_size.area() == 0) r.fail("imageSize2", "missing");
  finish(r, out.rig, options);
  out.description = r.name() + " (OpenCV stereo calibration)";
  return out;
}

LoadedRig read_any(const cv::FileStorage& fs, const std::string& name, const std::string& path,
                   const RigLoadOptions& options) {
  const Reader r(fs, name);
  const cv::FileNode root = fs.root();
  if (root.empty() || !root.isMap() || root.size() == 0) r.fail("", "empty file, or not a map of keys");
  const cv::FileNode format = root["format"];
  if (!format.empty()) {
    if (!format.isString() || static_cast<std::string>(format) != "gridlight-rig") {
      r.fail("format", "unknown format (expected 'gridlight-rig')");
    }
    return read_gridlight(r, options);
  }
  if (!root["camK"].empty()) return read_procamcalib(r, options, path);
  if (!root["K1"].empty() || !root["M1"].empty()) return read_opencv_stereo(r, options);
  r.fail("", "unrecognised rig format: expected 'format: gridlight-rig', ProCamCalib keys (camK, prjK, R, T) or "
             "OpenCV stereo keys (K1/M1, D1, K2/M2, D2, R, T)");
}

void write_distortion(cv::FileStorage& fs, const std::string& key, const std::vector<double>& d) {
  std::vector<double> v = d;
  if (v.empty()) v.assign(4, 0.0);  // formats other than ours require a distortion entry
  fs << key << cv::Mat(v, true).reshape(1, 1);
}

}  // namespace

const char* to_string(RigFileFormat format) {
  switch (format) {
    case RigFileFormat::kGridlight: return "Gridlight rig";
    case RigFileFormat::kProCamCalib: return "ProCamCalib";
    case RigFileFormat::kOpenCvStereo: return "OpenCV stereo";
  }
  return "unknown";
}

LoadedRig load_rig(const std::string& path, const RigLoadOptions& options) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw FileError(path, "", "file not found");
  if (fs::is_directory(path, ec)) throw FileError(path, "", "is a folder, expected a rig file");
  precheck_file(path);
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw FileError(path, "", "cannot be parsed (truncated or not YAML/XML/JSON)");
  }
  if (!fs.isOpened()) throw FileError(path, "", "cannot be opened or parsed");
  return read_any(fs, path, path, options);
}

LoadedRig parse_rig(const std::string& text, const std::string& name, const RigLoadOptions& options) {
  if (text.empty()) throw FileError(name, "", "empty text");
  if (text.size() > kMaxRigFileBytes) throw FileError(name, "", "too big for a rig file");
  check_yaml_structure(text, name);
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  } catch (const cv::Exception&) {
    throw FileError(name, "", "cannot be parsed");
  }
  if (!fs.isOpened()) throw FileError(name, "", "cannot be parsed");
  return read_any(fs, name, "", options);
}

void save_rig(const std::string& path, const RigCalibration& rig, RigFileFormat format) {
  rig.check();
  const fs::path target(path);
  const fs::path tmp = target.parent_path() / (".tmp-" + target.filename().string());
  {
    cv::FileStorage fs;
    try {
      fs.open(tmp.string(), cv::FileStorage::WRITE);
    } catch (const cv::Exception&) {
    }
    if (!fs.isOpened()) throw FileError(path, "", "cannot be written");
    switch (format) {
      case RigFileFormat::kGridlight: {
        fs << "format" << "gridlight-rig";
        fs << "version" << kGridlightRigFormatVersion;
        fs << "units" << rig.units;
        for (const char* device : {"camera", "projector"}) {
          const CameraIntrinsics& in = std::string(device) == "camera" ? rig.camera : rig.projector;
          fs << device << "{";
          fs << "width" << in.image_size.width << "height" << in.image_size.height;
          fs << "fx" << in.fx << "fy" << in.fy << "cx" << in.cx << "cy" << in.cy;
          if (!in.distortion.empty()) fs << "distortion" << cv::Mat(in.distortion, true).reshape(1, 1);
          fs << "}";
        }
        fs << "prj_from_cam" << "{" << "R" << cv::Mat(rig.prj_from_cam.R) << "T" << cv::Mat(rig.prj_from_cam.t) << "}";
        break;
      }
      case RigFileFormat::kProCamCalib: {
        cv::Matx33d camK = rig.camera.K(), prjK = rig.projector.K();
        camK(0, 2) += 1.0;
        camK(1, 2) += 1.0;
        prjK(0, 2) += 1.0;
        prjK(1, 2) += 1.0;
        fs << "camK" << cv::Mat(camK);
        write_distortion(fs, "camKc", rig.camera.distortion);
        fs << "prjK" << cv::Mat(prjK);
        write_distortion(fs, "prjKc", rig.projector.distortion);
        fs << "R" << cv::Mat(rig.prj_from_cam.R) << "T" << cv::Mat(rig.prj_from_cam.t);
        fs << "camW" << rig.camera.image_size.width << "camH" << rig.camera.image_size.height;
        fs << "prjW" << rig.projector.image_size.width << "prjH" << rig.projector.image_size.height;
        break;
      }
      case RigFileFormat::kOpenCvStereo: {
        fs << "K1" << cv::Mat(rig.camera.K());
        write_distortion(fs, "D1", rig.camera.distortion);
        fs << "K2" << cv::Mat(rig.projector.K());
        write_distortion(fs, "D2", rig.projector.distortion);
        fs << "R" << cv::Mat(rig.prj_from_cam.R) << "T" << cv::Mat(rig.prj_from_cam.t);
        fs << "imageSize1" << std::vector<int>{rig.camera.image_size.width, rig.camera.image_size.height};
        fs << "imageSize2" << std::vector<int>{rig.projector.image_size.width, rig.projector.image_size.height};
        break;
      }
    }
    fs.release();
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw FileError(path, "", "cannot be written (rename failed)");
  }
}

}  // namespace gridlight
