#include "gridlight/platform/replay_source.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/core/error.hpp"
#include "recording_format.hpp"

namespace gridlight {
namespace fs = std::filesystem;
using namespace recording;

namespace {

std::string join(const std::string& folder, const std::string& name) { return (fs::path(folder) / name).string(); }

std::string read_string(const cv::FileNode& root, const std::string& path, const char* key, bool required) {
  const cv::FileNode node = root[key];
  if (node.empty() || node.isNone()) {
    if (required) throw FileError(path, key, "missing");
    return {};
  }
  if (!node.isString()) throw FileError(path, key, "must be a string");
  return node.string();
}

int read_int(const cv::FileNode& root, const std::string& path, const char* key) {
  const cv::FileNode node = root[key];
  if (node.empty() || node.isNone()) throw FileError(path, key, "missing");
  if (!node.isInt()) throw FileError(path, key, "must be an integer");
  return int(node);
}

// The rows of a CSV file with a known header. A last line without its newline is a row the
// recorder was writing when it stopped: dropped when `allow_partial`, an error otherwise.
std::vector<std::vector<std::string>> read_csv(const std::string& path, const char* header, bool allow_partial) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "", "missing or unreadable");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  std::vector<std::string> lines;
  std::size_t start = 0;
  bool partial = false;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string::npos) {
      lines.push_back(text.substr(start));
      partial = true;
      break;
    }
    lines.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  if (lines.empty() || lines.front() != header) throw FileError(path, "line 1", std::string("expected the header '") + header + "'");
  if (partial) {
    if (!allow_partial) throw FileError(path, "line " + std::to_string(lines.size()), "cut short (no end of line)");
    lines.pop_back();
  }
  std::vector<std::vector<std::string>> rows;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    std::vector<std::string> fields;
    std::stringstream line(lines[i]);
    std::string field;
    while (std::getline(line, field, ',')) fields.push_back(field);
    rows.push_back(std::move(fields));
  }
  return rows;
}

double parse_double(const std::string& text, const std::string& path, std::size_t line) {
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno == ERANGE)
    throw FileError(path, "line " + std::to_string(line), "'" + text + "' is not a number");
  return value;
}

long long parse_integer(const std::string& text, const std::string& path, std::size_t line) {
  char* end = nullptr;
  errno = 0;
  const long long value = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno == ERANGE || value < 0)
    throw FileError(path, "line " + std::to_string(line), "'" + text + "' is not a non-negative integer");
  return value;
}

}  // namespace

RecordingManifest read_recording_manifest(const std::string& folder) {
  const std::string path = join(folder, kManifest);
  std::error_code error;
  if (!fs::is_regular_file(path, error)) throw FileError(path, "", "missing: is this a Gridlight recording folder?");
  RecordingManifest manifest;
  try {
    cv::FileStorage in(path, cv::FileStorage::READ);
    if (!in.isOpened()) throw FileError(path, "", "cannot be read");
    const cv::FileNode root = in.root();
    const std::string format = read_string(root, path, "format", true);
    if (format != kFormatName) throw FileError(path, "format", "is '" + format + "', expected '" + kFormatName + "'");
    manifest.version = read_int(root, path, "version");
    if (manifest.version < 1) throw FileError(path, "version", "must be 1 or more");
    if (manifest.version > kRecordingFormatVersion)
      throw FileError(path, "version", std::to_string(manifest.version) + " is newer than this reader (" +
                                           std::to_string(kRecordingFormatVersion) + ")");
    manifest.created = read_string(root, path, "created", false);
    manifest.source = read_string(root, path, "source", false);
    const cv::FileNode size = root["image_size"];
    if (!size.isSeq() || size.size() != 2 || !size[0].isInt() || !size[1].isInt())
      throw FileError(path, "image_size", "must be [width, height]");
    manifest.image_size = cv::Size(int(size[0]), int(size[1]));
    const int count = read_int(root, path, "frame_count");
    if (count < 0) throw FileError(path, "frame_count", "must not be negative");
    manifest.frame_count = count;
    manifest.complete = read_int(root, path, "complete") != 0;
    manifest.frames_pattern = read_string(root, path, "frames", true);
    if (manifest.frames_pattern != kFramesPattern)
      throw FileError(path, "frames", "is '" + manifest.frames_pattern + "', version 1 has '" + kFramesPattern + "'");
    manifest.timestamps_file = read_string(root, path, "timestamps", true);
    manifest.poses_file = read_string(root, path, "poses", false);
    manifest.rig_file = read_string(root, path, "rig", false);
    manifest.pattern_file = read_string(root, path, "pattern", false);
  } catch (const cv::Exception& e) {
    throw FileError(path, "", "not a valid YAML manifest: " + e.msg);
  }
  return manifest;
}

void ReplayOptions::check() const {
  if (folder.empty()) throw InvalidArgument("ReplayOptions.folder: empty path");
}

ReplaySource::ReplaySource(ReplayOptions options) : options_(std::move(options)), pacer_(options_.pacing) { options_.check(); }

void ReplaySource::open() {
  if (open_) throw InvalidState(options_.folder + ": replay already open");
  RecordingManifest manifest = read_recording_manifest(options_.folder);
  const std::string manifest_path = join(options_.folder, kManifest);

  const std::string timestamps_path = join(options_.folder, manifest.timestamps_file);
  std::vector<Row> rows;
  std::size_t line = 1;
  for (const auto& fields : read_csv(timestamps_path, kTimestampsHeader, !manifest.complete)) {
    ++line;
    if (fields.size() != 3) throw FileError(timestamps_path, "line " + std::to_string(line), "needs 3 fields");
    Row row{parse_integer(fields[0], timestamps_path, line),
            std::uint64_t(parse_integer(fields[1], timestamps_path, line)), parse_double(fields[2], timestamps_path, line)};
    if (row.index != static_cast<long long>(rows.size()))
      throw FileError(timestamps_path, "line " + std::to_string(line), "index " + fields[0] + " out of order");
    rows.push_back(row);
  }
  if (manifest.complete && static_cast<long long>(rows.size()) != manifest.frame_count)
    throw FileError(manifest_path, "frame_count", "says " + std::to_string(manifest.frame_count) + ", " +
                                                       manifest.timestamps_file + " has " + std::to_string(rows.size()) + " rows");

  std::map<long long, RigidTransform> poses;
  if (!manifest.poses_file.empty()) {
    const std::string poses_path = join(options_.folder, manifest.poses_file);
    line = 1;
    for (const auto& fields : read_csv(poses_path, kPosesHeader, !manifest.complete)) {
      ++line;
      if (fields.size() != 14) throw FileError(poses_path, "line " + std::to_string(line), "needs 14 fields");
      const long long index = parse_integer(fields[0], poses_path, line);
      if (index >= static_cast<long long>(rows.size()))
        throw FileError(poses_path, "line " + std::to_string(line), "frame " + fields[0] + " is not in the recording");
      RigidTransform pose;
      for (int k = 0; k < 9; ++k) pose.R(k / 3, k % 3) = parse_double(fields[2 + k], poses_path, line);
      for (int k = 0; k < 3; ++k) pose.t[k] = parse_double(fields[11 + k], poses_path, line);
      poses[index] = pose;
    }
  }
  std::optional<RigCalibration> rig;
  if (!manifest.rig_file.empty()) rig = load_rig(join(options_.folder, manifest.rig_file)).rig;
  if (!manifest.pattern_file.empty() && !fs::is_regular_file(join(options_.folder, manifest.pattern_file)))
    throw FileError(join(options_.folder, manifest.pattern_file), "", "listed in the manifest but missing");

  manifest_ = std::move(manifest);
  rows_ = std::move(rows);
  poses_ = std::move(poses);
  rig_ = std::move(rig);
  next_index_ = 0;
  open_ = true;
}

void ReplaySource::start() {
  if (!open_) throw InvalidState(options_.folder + ": start() before open()");
  if (started_) return;
  started_ = true;
  pacer_.restart();
}

FrameStatus ReplaySource::next(Frame& frame, std::chrono::milliseconds timeout) {
  if (!started_) throw InvalidState(options_.folder + ": next() outside start() and stop()");
  if (next_index_ >= rows_.size()) return FrameStatus::kEndOfStream;
  const Row& row = rows_[next_index_];
  if (!pacer_.wait_until_due(row.timestamp, timeout)) return FrameStatus::kTimeout;
  const std::string path = join(options_.folder, frame_file(row.index));
  cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  if (image.empty()) throw FileError(path, "", "missing or does not decode");
  if (image.size() != manifest_.image_size) throw FileError(path, "", "size differs from the manifest's image_size");
  frame.image = image;
  frame.timestamp = row.timestamp;
  frame.sequence = row.sequence;
  const auto pose = poses_.find(row.index);
  frame.cam_from_world = pose == poses_.end() ? std::nullopt : std::optional<RigidTransform>(pose->second);
  ++next_index_;
  return FrameStatus::kFrame;
}

void ReplaySource::stop() { started_ = false; }

void ReplaySource::close() noexcept {
  started_ = false;
  open_ = false;
  rows_.clear();
  poses_.clear();
  rig_.reset();
}

SourceInfo ReplaySource::info() const {
  if (!open_) throw InvalidState(options_.folder + ": replay not open");
  SourceInfo info;
  info.image_size = manifest_.image_size;
  info.frame_count = static_cast<long long>(rows_.size());
  if (rows_.size() > 1) {
    const double span = rows_.back().timestamp - rows_.front().timestamp;
    if (span > 0) info.fps = double(rows_.size() - 1) / span;
  }
  std::ostringstream text;
  text << "replay " << options_.folder << " (" << rows_.size() << " frames" << (manifest_.complete ? "" : ", cut short")
       << (manifest_.source.empty() ? "" : ", recorded from " + manifest_.source) << ")";
  info.description = text.str();
  return info;
}

const RecordingManifest& ReplaySource::manifest() const {
  if (!open_) throw InvalidState(options_.folder + ": replay not open");
  return manifest_;
}

std::string ReplaySource::pattern_descriptor_path() const {
  if (!open_) throw InvalidState(options_.folder + ": replay not open");
  return manifest_.pattern_file.empty() ? std::string() : fs::absolute(join(options_.folder, manifest_.pattern_file)).string();
}

}  // namespace gridlight
