// gridlight-camera-probe: checks a V4L2 camera the way Gridlight will use it. Lists what the
// device offers, opens it with the given options, streams a number of frames, prints rate and
// drop counts, and optionally records the frames as a session (see recording.hpp).
//
// Exit codes: 0 all frames arrived, 1 an error or a lost/stalled device, 2 bad command line.

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <optional>
#include <string>

#include "gridlight/core/error.hpp"
#include "gridlight/platform/recording.hpp"
#include "gridlight/platform/v4l2_camera.hpp"

namespace {

const char* kUsage =
    "usage: gridlight-camera-probe [--device /dev/video0] [--size 640x480] [--fps 30]\n"
    "                              [--format any|yuyv|mjpeg] [--exposure-ms MS] [--gain N]\n"
    "                              [--frames 60] [--record DIR] [--list]\n"
    "  --list    only print what the device offers\n"
    "  --record  write the frames as a Gridlight recording to DIR (must be new or empty)\n";

int usage(const std::string& problem) {
  std::cerr << "gridlight-camera-probe: " << problem << "\n" << kUsage;
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace gridlight;
  V4l2CameraOptions options;
  int frames = 60;
  bool list_only = false;
  std::string record;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::optional<std::string> {
      if (i + 1 >= argc) return std::nullopt;
      return std::string(argv[++i]);
    };
    if (arg == "--help" || arg == "-h") {
      std::cout << kUsage;
      return 0;
    } else if (arg == "--list") {
      list_only = true;
    } else if (arg == "--device" || arg == "--size" || arg == "--fps" || arg == "--format" || arg == "--exposure-ms" ||
               arg == "--gain" || arg == "--frames" || arg == "--record") {
      const auto v = value();
      if (!v) return usage(arg + " needs a value");
      char* end = nullptr;
      if (arg == "--device") {
        options.device = *v;
      } else if (arg == "--size") {
        int w = 0, h = 0;
        char x = 0;
        if (std::sscanf(v->c_str(), "%d%c%d", &w, &x, &h) != 3 || x != 'x') return usage("--size takes WIDTHxHEIGHT");
        options.size = {w, h};
      } else if (arg == "--fps") {
        options.fps = std::strtod(v->c_str(), &end);
        if (*end) return usage("--fps takes a number");
      } else if (arg == "--format") {
        if (*v == "any") options.format = V4l2PixelFormat::kAny;
        else if (*v == "yuyv") options.format = V4l2PixelFormat::kYuyv;
        else if (*v == "mjpeg") options.format = V4l2PixelFormat::kMjpeg;
        else return usage("--format takes any, yuyv or mjpeg");
      } else if (arg == "--exposure-ms") {
        options.exposure_ms = std::strtod(v->c_str(), &end);
        if (*end) return usage("--exposure-ms takes a number");
      } else if (arg == "--gain") {
        options.gain = int(std::strtol(v->c_str(), &end, 10));
        if (*end) return usage("--gain takes an integer");
      } else if (arg == "--frames") {
        frames = int(std::strtol(v->c_str(), &end, 10));
        if (*end || frames < 1) return usage("--frames takes a positive integer");
      } else {
        record = *v;
      }
    } else {
      return usage("unknown argument " + arg);
    }
  }

  try {
    std::cout << query_v4l2_device(options.device).to_text();
    if (list_only) return 0;
    V4l2Camera camera(options);
    camera.open();
    std::cout << "opened: " << camera.info().description << "\n";
    const auto& n = camera.negotiation();
    std::cout << "  stride " << n.bytes_per_line << " bytes, " << n.image_bytes << " bytes per buffer, " << n.buffer_count
              << " buffers";
    if (n.exposure_ms) std::cout << ", exposure " << *n.exposure_ms << " ms";
    if (n.gain) std::cout << ", gain " << *n.gain;
    std::cout << "\n";
    for (const auto& note : n.notes) std::cout << "  note: " << note << "\n";

    std::optional<SessionRecorder> recorder;
    if (!record.empty()) {
      RecordingOptions recording;
      recording.folder = record;
      recording.source_description = camera.info().description;
      recorder.emplace(recording);
    }
    camera.start();
    Frame frame;
    double first = 0.0, last = 0.0;
    for (int i = 0; i < frames; ++i) {
      const FrameStatus status = camera.next(frame, std::chrono::milliseconds(2000));
      if (status != FrameStatus::kFrame) {
        std::cerr << "frame " << i << ": " << to_string(status)
                  << (camera.last_error().empty() ? "" : " (" + camera.last_error() + ")") << "\n";
        return 1;
      }
      if (i == 0) first = frame.timestamp;
      last = frame.timestamp;
      if (recorder) recorder->write(frame);
    }
    camera.stop();
    const auto& s = camera.stats();
    const double fps = frames > 1 && last > first ? (frames - 1) / (last - first) : 0.0;
    std::cout << frames << " frames at " << fps << " fps by the driver's time stamps; dropped: " << s.dropped_corrupt
              << " corrupt, " << s.dropped_short << " short, " << s.dropped_error_flag << " flagged; " << s.sequence_gaps
              << " frames skipped by the driver\n";
    if (recorder) {
      recorder->finish();
      std::cout << "recorded to " << record << "\n";
    }
    return 0;
  } catch (const gridlight::Error& e) {
    std::cerr << "gridlight-camera-probe: " << e.what() << "\n";
    return 1;
  }
}
