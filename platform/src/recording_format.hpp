#pragma once
// Names and number formatting shared by the recorder and the replay, so both sides agree.

#include <string>

namespace gridlight::recording {

constexpr const char* kFormatName = "gridlight-recording";
constexpr const char* kManifest = "manifest.yml";
constexpr const char* kFramesFolder = "frames";
constexpr const char* kFramesPattern = "frames/%06d.png";
constexpr const char* kTimestamps = "timestamps.csv";
constexpr const char* kPoses = "poses.csv";
constexpr const char* kRig = "rig.yml";
constexpr const char* kPattern = "pattern.yml";
constexpr const char* kTimestampsHeader = "index,sequence,timestamp";
constexpr const char* kPosesHeader = "index,timestamp,r00,r01,r02,r10,r11,r12,r20,r21,r22,tx,ty,tz";

// "frames/000042.png"
std::string frame_file(long long index);
// 17 significant digits: parses back to the same double.
std::string exact(double value);

}  // namespace gridlight::recording
