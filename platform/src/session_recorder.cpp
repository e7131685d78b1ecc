#include <opencv2/imgcodecs.hpp>

#include <ctime>
#include <filesystem>
#include <fstream>

#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/core/error.hpp"
#include "gridlight/platform/recording.hpp"
#include "recording_format.hpp"

namespace gridlight {
namespace fs = std::filesystem;
using namespace recording;

namespace {

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

std::string join(const std::string& folder, const std::string& name) { return (fs::path(folder) / name).string(); }

}  // namespace

struct SessionRecorder::Files {
  std::ofstream timestamps;
  std::ofstream poses;
};

void RecordingOptions::check() const {
  if (folder.empty()) throw InvalidArgument("RecordingOptions.folder: empty path");
  if (png_compression < 0 || png_compression > 9) throw InvalidArgument("RecordingOptions.png_compression: must be 0..9");
}

SessionRecorder::SessionRecorder(RecordingOptions options) : options_(std::move(options)), files_(std::make_unique<Files>()) {
  options_.check();
  const std::string& folder = options_.folder;
  std::error_code error;
  if (fs::exists(folder, error)) {
    if (!fs::is_directory(folder, error)) throw FileError(folder, "", "exists and is not a folder");
    if (!fs::is_empty(folder, error)) {
      if (!options_.overwrite) throw FileError(folder, "", "is not empty; choose a new folder or set overwrite");
      // Only what a recording consists of goes; anything else a person put there stays.
      for (const char* name : {kManifest, kTimestamps, kPoses, kRig, kPattern}) fs::remove(join(folder, name), error);
      fs::remove_all(join(folder, kFramesFolder), error);
    }
  }
  fs::create_directories(join(folder, kFramesFolder), error);
  if (error) throw FileError(folder, "", "cannot create: " + error.message());
  files_->timestamps.open(join(folder, kTimestamps), std::ios::out | std::ios::trunc);
  if (!files_->timestamps) throw FileError(join(folder, kTimestamps), "", "cannot write");
  files_->timestamps << kTimestampsHeader << "\n" << std::flush;
  created_ = utc_now();
  write_manifest(false);
}

SessionRecorder::~SessionRecorder() {
  if (finished_) return;
  try {
    finish();
  } catch (...) {
    // A destructor cannot report; the CSV rows already on disk keep the session replayable.
  }
}

void SessionRecorder::save_rig(const RigCalibration& rig) {
  if (finished_) throw InvalidState(options_.folder + ": recording already finished");
  gridlight::save_rig(join(options_.folder, kRig), rig);
  has_rig_ = true;
  write_manifest(false);
}

void SessionRecorder::copy_pattern_descriptor(const std::string& path) {
  if (finished_) throw InvalidState(options_.folder + ": recording already finished");
  std::error_code error;
  if (!fs::is_regular_file(path, error)) throw FileError(path, "", "no such file (pattern descriptor)");
  fs::copy_file(path, join(options_.folder, kPattern), fs::copy_options::overwrite_existing, error);
  if (error) throw FileError(path, "", "cannot copy into the recording: " + error.message());
  has_pattern_ = true;
  write_manifest(false);
}

void SessionRecorder::write(const Frame& frame) {
  write_frame(frame, frame.cam_from_world ? &*frame.cam_from_world : nullptr);
}

void SessionRecorder::write(const Frame& frame, const RigidTransform& cam_from_world) { write_frame(frame, &cam_from_world); }

void SessionRecorder::write_frame(const Frame& frame, const RigidTransform* pose) {
  if (finished_) throw InvalidState(options_.folder + ": recording already finished");
  if (frame.image.empty() || frame.image.type() != CV_8UC3) throw InvalidArgument("SessionRecorder::write: frames must be BGR8");
  const bool first = frame_count_ == 0;
  if (!first && frame.image.size() != image_size_)
    throw InvalidArgument("SessionRecorder::write: frame " + std::to_string(frame_count_) + " is " +
                          std::to_string(frame.image.cols) + "x" + std::to_string(frame.image.rows) +
                          ", the session's frames are " + std::to_string(image_size_.width) + "x" +
                          std::to_string(image_size_.height));
  const std::string image_path = join(options_.folder, frame_file(frame_count_));
  bool written = false;
  try {
    written = cv::imwrite(image_path, frame.image, {cv::IMWRITE_PNG_COMPRESSION, options_.png_compression});
  } catch (const cv::Exception& e) {
    throw FileError(image_path, "", std::string("cannot write: ") + e.what());
  }
  if (!written) throw FileError(image_path, "", "cannot write");
  // The row goes after the image: a row on disk always has its image.
  files_->timestamps << frame_count_ << "," << frame.sequence << "," << exact(frame.timestamp) << "\n" << std::flush;
  if (!files_->timestamps) throw FileError(join(options_.folder, kTimestamps), "", "cannot write");
  if (pose) {
    if (!files_->poses.is_open()) {
      files_->poses.open(join(options_.folder, kPoses), std::ios::out | std::ios::trunc);
      files_->poses << kPosesHeader << "\n";
    }
    auto& out = files_->poses;
    out << frame_count_ << "," << exact(frame.timestamp);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out << "," << exact(pose->R(r, c));
    for (int i = 0; i < 3; ++i) out << "," << exact(pose->t[i]);
    out << "\n" << std::flush;
    if (!out) throw FileError(join(options_.folder, kPoses), "", "cannot write");
  }
  ++frame_count_;
  if (first) image_size_ = frame.image.size();
  const bool first_pose = pose && !has_poses_;
  has_poses_ = has_poses_ || pose;
  if (first || first_pose) write_manifest(false);
}

void SessionRecorder::finish() {
  if (finished_) return;
  files_->timestamps.close();
  files_->poses.close();
  write_manifest(true);
  finished_ = true;
}

void SessionRecorder::write_manifest(bool complete) {
  const std::string path = join(options_.folder, kManifest);
  const std::string temporary = path + ".tmp.yml";  // FileStorage picks the format by extension
  try {
    cv::FileStorage out(temporary, cv::FileStorage::WRITE);
    if (!out.isOpened()) throw FileError(temporary, "", "cannot write");
    out << "format" << kFormatName;
    out << "version" << kRecordingFormatVersion;
    out << "created" << created_;
    out << "source" << options_.source_description;
    out << "image_size" << "[" << image_size_.width << image_size_.height << "]";
    out << "frame_count" << int(frame_count_);
    out << "complete" << int(complete);
    out << "frames" << kFramesPattern;
    out << "timestamps" << kTimestamps;
    out << "poses" << (has_poses_ ? kPoses : "");
    out << "rig" << (has_rig_ ? kRig : "");
    out << "pattern" << (has_pattern_ ? kPattern : "");
    out.release();
  } catch (const cv::Exception& e) {
    throw FileError(temporary, "", std::string("cannot write: ") + e.what());
  }
  std::error_code error;
  fs::rename(temporary, path, error);  // atomic: a reader sees the old manifest or the new one
  if (error) throw FileError(path, "", "cannot write: " + error.message());
}

}  // namespace gridlight
