// gridlight-ar: the AR loop of a Gridlight app, through the public C API only (gridlight.h).
//
//   1. open a frame source: a V4L2 camera, an image folder or video, a recording, or (the
//      default) the virtual rig;
//   2. show the pattern: full screen on the projector's display (--projector-display, SDL2), or
//      write it as a PNG and, with a camera on a terminal, wait until the user has it on the
//      projector;
//   3. grab the scan frame (pattern on) and the reference frame (pattern off, same pose), scan;
//   4. track every further frame, draw virtual content over it, live in a window when there is a
//      display (SDL2) or to PNGs when headless, print state, fps and inliers once a second;
//      optionally record everything (--record), write a video (--video) and the poses (--poses).
//
// Exit codes: 0 done, 1 a runtime error (the message says what failed), 2 a bad command line.

#include <gridlight/gridlight.h>

#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iterator>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "windows.h"

namespace {

using gridlight_ar::LiveWindow;
using gridlight_ar::PatternWindow;
using gridlight_ar::Screen;
using gridlight_ar::UserRequest;
using gridlight_ar::WindowError;

enum class WindowMode { kAuto, kOn, kOff };

struct Args {
  std::string device, source, replay, rig, record, poses, video, out = "gridlight-ar-output";
  int width = 640, height = 480;
  double fps = 30.0, exposure_ms = 0.0;
  int32_t format = GRIDLIGHT_V4L2_FORMAT_ANY;
  int frames = 60;         // frames to track (0: until the source ends)
  int supersampling = 2;   // virtual rig
  int settle = 10;         // camera frames dropped before each grab (exposure, projector latency)
  bool wait = true;        // wait for Enter on a terminal before grabbing
  bool overlays = true;
  WindowMode window = WindowMode::kAuto;
  int projector_display = -1;  // SDL display index; -1: write pattern.png instead
  bool list_displays = false;
  bool save_overlays = false;  // overlay PNGs as well as the live window
};

const char* const kUsage =
    "usage: gridlight-ar [--device /dev/videoN | --source FOLDER|VIDEO | --replay DIR] [--rig RIG]\n"
    "                    [--frames N] [--out DIR] [--video FILE] [--record DIR] [--poses CSV]\n"
    "                    [options]\n"
    "\n"
    "Scans the scene once with the projected colour grid, then tracks the camera and draws a cube\n"
    "and axes over every frame. Without a source it runs on the virtual rig (no hardware).\n"
    "\n"
    "  --device PATH        V4L2 camera (e.g. /dev/video0); see docs/getting-started.md\n"
    "  --source PATH        image folder or video file: frame 0 = scan frame, 1 = reference frame\n"
    "  --replay DIR         a recording made with --record (its rig unless --rig is given)\n"
    "  --rig FILE           rig calibration (Gridlight, ProCamCalib or OpenCV stereo YAML);\n"
    "                       default: the virtual rig's thesis camera and projector\n"
    "  --frames N           frames to track after the scan (default 60; 0: until the source ends)\n"
    "  --out DIR            pattern.png, scan/reference frames and overlay_NNNN.png (default\n"
    "                       gridlight-ar-output)\n"
    "  --video FILE         also write every tracked frame (overlay when posed, the camera frame\n"
    "                       when not) to a Motion-JPEG AVI at the camera rate\n"
    "  --record DIR         record every frame read (scan, reference, tracked) and the results\n"
    "  --poses CSV          one row per tracked frame: state, inliers, pose, ground truth if known\n"
    "  --size WxH           camera size (default 640x480: the rig's calibration size)\n"
    "  --fps F              camera rate (default 30)\n"
    "  --format any|yuyv|mjpeg   camera pixel format (default any)\n"
    "  --exposure-ms MS     manual camera exposure (the thesis used 15)\n"
    "  --settle N           camera frames to drop before each grab (default 10)\n"
    "  --supersampling N    virtual rig samples per pixel per axis (default 2)\n"
    "  --no-wait            never wait for Enter\n"
    "  --no-overlays        do not draw overlays (poses and the status lines only)\n"
    "\n"
    "Windows (SDL2):\n"
    "  --projector-display N  show the pattern full screen on display N (see --list-displays),\n"
    "                       then plain white for the reference frame and the tracking\n"
    "  --window             show the overlay live in a window (the default when DISPLAY or\n"
    "                       WAYLAND_DISPLAY is set); Esc or closing it ends the run\n"
    "  --headless           no windows: overlay_NNNN.png in --out (the default without a display)\n"
    "  --save-overlays      with a window, write overlay_NNNN.png as well\n"
    "  --list-displays      list the displays and exit\n"
    "  --help               this text\n";

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "gridlight-ar: %s\n\n%s", message.c_str(), kUsage);
  std::exit(2);
}

int parse_int(const std::string& flag, const char* text, int lo, int hi) {
  char* end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || v < lo || v > hi) {
    usage_error(flag + " takes an integer in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got '" + text + "'");
  }
  return static_cast<int>(v);
}

double parse_double(const std::string& flag, const char* text, double lo, double hi) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || !(v >= lo && v <= hi)) {
    usage_error(flag + " takes a number in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got '" + text + "'");
  }
  return v;
}

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    if (f == "--help" || f == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    }
    if (f == "--no-wait") { a.wait = false; continue; }
    if (f == "--no-overlays") { a.overlays = false; continue; }
    if (f == "--window") { a.window = WindowMode::kOn; continue; }
    if (f == "--headless") { a.window = WindowMode::kOff; continue; }
    if (f == "--save-overlays") { a.save_overlays = true; continue; }
    if (f == "--list-displays") { a.list_displays = true; continue; }
    static const char* const kValued[] = {"--device", "--source", "--replay", "--rig", "--record", "--poses", "--video", "--out",
                                          "--frames", "--supersampling", "--settle", "--fps", "--exposure-ms",
                                          "--size", "--format", "--projector-display"};
    if (std::find(std::begin(kValued), std::end(kValued), f) == std::end(kValued)) {
      usage_error(f.rfind("-", 0) == 0 ? "unknown option '" + f + "'" : "unexpected argument '" + f + "'");
    }
    if (i + 1 >= argc) usage_error(f + " needs a value");
    const char* v = argv[++i];
    if (f == "--device") a.device = v;
    else if (f == "--source") a.source = v;
    else if (f == "--replay") a.replay = v;
    else if (f == "--rig") a.rig = v;
    else if (f == "--record") a.record = v;
    else if (f == "--poses") a.poses = v;
    else if (f == "--video") a.video = v;
    else if (f == "--out") a.out = v;
    else if (f == "--frames") a.frames = parse_int(f, v, 0, 1000000);
    else if (f == "--supersampling") a.supersampling = parse_int(f, v, 1, 8);
    else if (f == "--settle") a.settle = parse_int(f, v, 0, 1000);
    else if (f == "--projector-display") a.projector_display = parse_int(f, v, 0, 63);
    else if (f == "--fps") a.fps = parse_double(f, v, 0.1, 1000);
    else if (f == "--exposure-ms") a.exposure_ms = parse_double(f, v, 0.01, 10000);
    else if (f == "--size") {
      if (std::sscanf(v, "%dx%d", &a.width, &a.height) != 2 || a.width <= 0 || a.height <= 0) {
        usage_error(std::string("--size takes WIDTHxHEIGHT, got '") + v + "'");
      }
    } else if (f == "--format") {
      const std::string s = v;
      if (s == "any") a.format = GRIDLIGHT_V4L2_FORMAT_ANY;
      else if (s == "yuyv") a.format = GRIDLIGHT_V4L2_FORMAT_YUYV;
      else if (s == "mjpeg") a.format = GRIDLIGHT_V4L2_FORMAT_MJPEG;
      else usage_error("--format takes any, yuyv or mjpeg, got '" + s + "'");
    }
  }
  const int sources = !a.device.empty() + !a.source.empty() + !a.replay.empty();
  if (sources > 1) usage_error("give at most one of --device, --source and --replay");
  if (!a.record.empty() && a.record == a.replay) usage_error("--record and --replay name the same folder");
  if (a.window == WindowMode::kOff && a.projector_display >= 0) {
    usage_error("--headless and --projector-display ask for no window and a window");
  }
  return a;
}

// A failed call: the message, with the library's detail, and exit code 1.
struct Failure {
  std::string message;
};

void check(int32_t status, const std::string& what) {
  if (status != GRIDLIGHT_OK) {
    throw Failure{what + ": " + gridlight_status_string(status) + ": " + gridlight_last_error_message()};
  }
}

// Owns the C handles so that every exit path releases them.
struct Handles {
  gridlight_rig* rig = nullptr;
  gridlight_source* source = nullptr;
  gridlight_session* session = nullptr;
  gridlight_scan* scan = nullptr;
  gridlight_renderer* renderer = nullptr;
  gridlight_recorder* recorder = nullptr;
  gridlight_video_writer* video = nullptr;
  ~Handles() {
    gridlight_video_writer_destroy(video);
    gridlight_recorder_destroy(recorder);
    gridlight_renderer_destroy(renderer);
    gridlight_scan_destroy(scan);
    gridlight_session_destroy(session);
    gridlight_source_destroy(source);
    gridlight_rig_destroy(rig);
  }
};

struct FileCloser {
  FILE* f = nullptr;
  ~FileCloser() {
    if (f) std::fclose(f);
  }
};

std::string frame_path(const std::string& dir, const char* stem, int index) {
  char name[64];
  std::snprintf(name, sizeof(name), "%s_%04d.png", stem, index);
  return dir + "/" + name;
}

void read_line() {
  int c;
  while ((c = std::getchar()) != '\n' && c != EOF) {
  }
}

// With windows open, their events are handled while waiting (Enter or space in a window counts
// as Enter, Esc or closing one stops the run), so that they stay responsive.
void wait_for_enter(const Args& a, const char* prompt, Screen* screen) {
  if (!a.wait || a.device.empty() || !isatty(STDIN_FILENO)) return;
  std::printf("%s, then press Enter... ", prompt);
  std::fflush(stdout);
  if (screen == nullptr) return read_line();
  for (;;) {
    pollfd in = {STDIN_FILENO, POLLIN, 0};
    if (::poll(&in, 1, 50) > 0) return read_line();
    const UserRequest r = screen->poll();
    if (r == UserRequest::kStop) throw Failure{"stopped in the window before tracking (Esc or window closed)"};
    if (r == UserRequest::kContinue) {
      std::printf("\n");
      return;
    }
  }
}

// The next frame: drops `settle` frames first (a camera's exposure and the projector's latency),
// retries a stall a few times, and says clearly when the stream has ended or the device is gone.
int32_t read_frame(gridlight_source* source, int settle, gridlight_image_view* view, gridlight_frame_info* info) {
  for (int dropped = 0;;) {
    int32_t status = GRIDLIGHT_ERROR_TIMEOUT;
    for (int tries = 0; tries < 5 && status == GRIDLIGHT_ERROR_TIMEOUT; ++tries) {
      *info = GRIDLIGHT_FRAME_INFO_INIT;
      status = gridlight_source_read(source, 1000, view, info);
    }
    if (status != GRIDLIGHT_OK || dropped++ >= settle) return status;
  }
}

int32_t progress(float fraction, const char* stage, void*) {
  std::printf("scan: %3.0f%% %s\n", fraction * 100.0, stage);
  std::fflush(stdout);
  return 0;
}

double rotation_error_deg(const gridlight_pose& a, const gridlight_pose& b) {
  // trace(Ra * Rb^T) = 1 + 2 cos(angle)
  double trace = 0;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) trace += a.rotation[3 * i + k] * b.rotation[3 * i + k];
  const double c = std::max(-1.0, std::min(1.0, (trace - 1.0) / 2.0));
  return std::acos(c) * 180.0 / 3.14159265358979323846;
}

// Camera centre in world coordinates: -R^T t.
void centre(const gridlight_pose& p, double c[3]) {
  for (int k = 0; k < 3; ++k) {
    c[k] = 0;
    for (int i = 0; i < 3; ++i) c[k] -= p.rotation[3 * i + k] * p.translation[i];
  }
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void write_pose(FILE* f, int has, const gridlight_pose& p) {
  std::fprintf(f, ",%d", has);
  for (double r : p.rotation) std::fprintf(f, ",%.17g", r);
  for (double t : p.translation) std::fprintf(f, ",%.17g", t);
}

// The windows this run uses. Opened before anything is written, so that a missing display or a
// wrong display index leaves nothing half-done behind.
struct Windows {
  std::unique_ptr<Screen> screen;
  std::unique_ptr<PatternWindow> pattern;
  std::unique_ptr<LiveWindow> live;
};

Windows open_windows(const Args& a) {
  Windows w;
  const bool asked = a.window == WindowMode::kOn || a.projector_display >= 0;
  if (asked) {
    w.screen = std::make_unique<Screen>();
  } else if (a.window == WindowMode::kAuto && gridlight_ar::display_server_named()) {
    if (!gridlight_ar::windows_built_in()) {
      std::printf("window: none, this build has no SDL2; overlays go to PNGs\n");
      return w;
    }
    try {
      w.screen = std::make_unique<Screen>();
    } catch (const WindowError& e) {
      std::printf("window: none (%s); overlays go to PNGs\n", e.what());
      return w;
    }
  } else {
    return w;
  }
  std::printf("window: SDL video driver %s, %zu display(s)\n", w.screen->driver().c_str(), w.screen->displays().size());
  if (a.projector_display >= 0) w.pattern = std::make_unique<PatternWindow>(*w.screen, a.projector_display);
  // --headless never gets here: with a screen, the overlay is always shown live, on another
  // display than the full-screen pattern when there is one.
  const int displays = static_cast<int>(w.screen->displays().size());
  const int live_display = a.projector_display == 0 && displays > 1 ? 1 : 0;
  w.live = std::make_unique<LiveWindow>(*w.screen, "gridlight-ar", live_display);
  return w;
}

std::string window_title(int32_t state, double fps, int inliers, int frame) {
  char title[160];
  std::snprintf(title, sizeof(title), "gridlight-ar: %s, %.1f fps, %d inliers (frame %d)",
                gridlight_tracking_state_string(state), fps, inliers, frame);
  return title;
}

int run(const Args& a) {
  Windows windows = open_windows(a);
  Screen* const screen = windows.screen.get();
  Handles h;
  // Warnings only (a camera control that could not be set...): errors come back from the failing
  // call with the same text, and the sample reports those itself.
  gridlight_set_log_callback(
      [](int32_t level, const char* message, void*) {
        if (level == GRIDLIGHT_LOG_WARNING) std::fprintf(stderr, "gridlight: warning: %s\n", message);
      },
      nullptr, GRIDLIGHT_LOG_WARNING);
  std::error_code ec;
  std::filesystem::create_directories(a.out, ec);
  if (ec) throw Failure{"cannot create the output folder " + a.out + ": " + ec.message()};

  // The source, and the rig that goes with it.
  if (!a.replay.empty()) {
    gridlight_file_source_options o = GRIDLIGHT_FILE_SOURCE_OPTIONS_INIT;
    o.kind = GRIDLIGHT_SOURCE_REPLAY;
    check(gridlight_source_open_file(a.replay.c_str(), &o, &h.source), "opening the recording " + a.replay);
    if (a.rig.empty()) check(gridlight_source_get_rig(h.source, &h.rig), "the recording's rig");
  }
  if (h.rig == nullptr) {
    if (a.rig.empty()) check(gridlight_rig_create_default(&h.rig), "the default rig");
    else check(gridlight_rig_load(a.rig.c_str(), 0, 0, &h.rig), "loading the rig " + a.rig);
  }
  gridlight_intrinsics camera;
  check(gridlight_rig_get(h.rig, &camera, nullptr, nullptr), "reading the rig");
  if (!a.device.empty()) {
    gridlight_camera_options o = GRIDLIGHT_CAMERA_OPTIONS_INIT;
    o.device = a.device.c_str();
    o.width = a.width;
    o.height = a.height;
    o.fps = a.fps;
    o.pixel_format = a.format;
    o.exposure_ms = a.exposure_ms;
    check(gridlight_source_open_camera(&o, &h.source), "opening the camera " + a.device);
  } else if (!a.source.empty()) {
    check(gridlight_source_open_file(a.source.c_str(), nullptr, &h.source), "opening " + a.source);
  } else if (h.source == nullptr) {
    gridlight_virtual_rig_options vr = GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT;
    vr.supersampling = a.supersampling;
    gridlight_virtual_rig_source_options o = GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT;
    o.virtual_rig = &vr;
    o.frames = a.frames > 0 ? a.frames : 60;
    o.projector = GRIDLIGHT_PROJECT_PATTERN;
    check(gridlight_source_open_virtual_rig(h.rig, &o, &h.source), "opening the virtual rig");
  }
  gridlight_source_info info = GRIDLIGHT_SOURCE_INFO_INIT;
  check(gridlight_source_get_info(h.source, &info), "source properties");
  std::printf("source: %s\n", info.description);
  if (info.width != camera.width || info.height != camera.height) {
    throw Failure{"the source delivers " + std::to_string(info.width) + "x" + std::to_string(info.height) +
                  " frames but the rig's camera was calibrated at " + std::to_string(camera.width) + "x" +
                  std::to_string(camera.height) + ": give --size or a rig made at that size"};
  }
  const bool is_camera = info.kind == GRIDLIGHT_SOURCE_V4L2;
  const bool is_virtual = info.kind == GRIDLIGHT_SOURCE_VIRTUAL_RIG;
  const int settle = is_camera ? a.settle : 0;

  if (!a.record.empty()) {
    gridlight_recorder_options o = GRIDLIGHT_RECORDER_OPTIONS_INIT;
    o.folder = a.record.c_str();
    o.source_description = info.description;
    o.rig = h.rig;
    check(gridlight_recorder_create(&o, &h.recorder), "starting the recording in " + a.record);
  }

  // The pattern, for the projector.
  int32_t pw = 0, ph = 0;
  check(gridlight_pattern_render(h.rig, nullptr, nullptr, 0, 0, &pw, &ph), "pattern size");
  std::vector<uint8_t> pattern(static_cast<size_t>(pw) * ph * 3);
  check(gridlight_pattern_render(h.rig, nullptr, pattern.data(), pattern.size(), pw * 3, &pw, &ph), "rendering the pattern");
  const gridlight_image_view pattern_view = {pattern.data(), pw, ph, pw * 3, GRIDLIGHT_PIXEL_BGR8, 0.0};
  const std::string pattern_png = a.out + "/pattern.png";
  check(gridlight_image_write(&pattern_view, pattern_png.c_str()), "writing " + pattern_png);
  if (windows.pattern) {
    std::printf("pattern: %s (%dx%d)\n", pattern_png.c_str(), pw, ph);
    windows.pattern->show(pattern_view);
    std::printf("pattern: full screen on display %d (%dx%d)\n", a.projector_display, windows.pattern->width(),
                windows.pattern->height());
    if (windows.pattern->width() != pw || windows.pattern->height() != ph) {
      std::fprintf(stderr,
                   "gridlight-ar: warning: display %d is %dx%d but the rig's projector is %dx%d: the pattern is "
                   "stretched to the display; set the projector's mode to %dx%d for the calibration to hold\n",
                   a.projector_display, windows.pattern->width(), windows.pattern->height(), pw, ph, pw, ph);
    }
  } else {
    std::printf("pattern: %s (%dx%d): show it full screen on the projector\n", pattern_png.c_str(), pw, ph);
  }

  // Scan frame and reference frame, from the same pose.
  gridlight_image_view view;
  gridlight_frame_info fi;
  std::vector<uint8_t> scan_pixels, reference_pixels;
  gridlight_image_view scan_view{}, reference_view{};
  const auto grab = [&](const char* what, std::vector<uint8_t>& pixels, gridlight_image_view& copy) {
    const int32_t s = read_frame(h.source, settle, &view, &fi);
    if (s == GRIDLIGHT_ERROR_END_OF_STREAM) throw Failure{std::string("the source ended before the ") + what};
    check(s, std::string("reading the ") + what);
    // The source owns its frame only until the next read: keep a copy.
    pixels.resize(static_cast<size_t>(view.stride_bytes) * view.height);
    std::memcpy(pixels.data(), view.data, pixels.size());
    copy = view;
    copy.data = pixels.data();
    if (h.recorder) check(gridlight_recorder_write(h.recorder, &view, &fi, nullptr), std::string("recording the ") + what);
    const std::string path = a.out + "/" + what + ".png";
    check(gridlight_image_write(&view, path.c_str()), "writing " + path);
    std::printf("scan: grabbed the %s (frame %llu)\n", what, static_cast<unsigned long long>(fi.sequence));
  };
  wait_for_enter(a,
                 windows.pattern ? "The pattern is on the projector: hold the camera still"
                                 : "Put pattern.png full screen on the projector and hold the camera still",
                 screen);
  grab("scan_frame", scan_pixels, scan_view);
  if (is_virtual) check(gridlight_source_set_projector(h.source, GRIDLIGHT_PROJECT_WHITE), "projector to white");
  if (windows.pattern) {
    // The projector goes white by itself: no second prompt, the camera stays where it was.
    windows.pattern->show_white();
    std::printf("pattern: display %d plain white for the reference frame\n", a.projector_display);
  } else {
    wait_for_enter(a, "Switch the projector to plain white (or off), camera still where it was", screen);
  }
  grab("reference_frame", reference_pixels, reference_view);

  check(gridlight_session_create(h.rig, nullptr, &h.session), "creating the session");
  gridlight_scan_options so = GRIDLIGHT_SCAN_OPTIONS_INIT;
  so.progress = progress;
  check(gridlight_session_scan(h.session, &scan_view, &reference_view, &so, &h.scan),
        "scanning (is the pattern in view and in focus?)");
  gridlight_scan_info si = GRIDLIGHT_SCAN_INFO_INIT;
  check(gridlight_scan_get_info(h.scan, &si), "scan counts");
  std::printf("scan: %d grid nodes decoded, %d triangulated, %d triangles, %d map points, %.0f ms\n", si.decoded,
              si.triangulated, si.triangles, si.map_points, si.milliseconds);

  // Content: a 60 mm cube and 80 mm axes before the scene, hidden behind the scanned surface.
  if (a.overlays) {
    gridlight_renderer_options ro = GRIDLIGHT_RENDERER_OPTIONS_INIT;
    ro.width = camera.width;
    ro.height = camera.height;
    ro.near_plane = 10.0;
    check(gridlight_renderer_create(&ro, &h.renderer), "creating the renderer");
    const double world_from_cube[16] = {1, 0, 0, 30, 0, 1, 0, 40, 0, 0, 1, 930, 0, 0, 0, 1};
    const double world_from_axes[16] = {1, 0, 0, -60, 0, 1, 0, 0, 0, 0, 1, 1000, 0, 0, 0, 1};
    check(gridlight_renderer_add_shape(h.renderer, GRIDLIGHT_SHAPE_CUBE, 60.0, world_from_cube, nullptr), "adding the cube");
    check(gridlight_renderer_add_shape(h.renderer, GRIDLIGHT_SHAPE_AXES, 80.0, world_from_axes, nullptr), "adding the axes");
    check(gridlight_renderer_set_occluder(h.renderer, h.scan), "setting the occluder");
  }
  wait_for_enter(a, "Scanned. Tracking next: move the camera slowly", screen);
  const bool write_overlays = !windows.live || a.save_overlays;
  if (windows.live) {
    std::printf("window: showing the overlay live (Esc or closing the window ends the run)%s\n",
                write_overlays ? "; overlay PNGs too" : "");
  }

  FileCloser poses;
  if (!a.poses.empty()) {
    poses.f = std::fopen(a.poses.c_str(), "w");
    if (!poses.f) throw Failure{"cannot write " + a.poses};
    std::fprintf(poses.f, "frame,timestamp,state,reason,inliers,rms_px,has_pose");
    for (const char* prefix : {"", "truth_"}) {
      if (*prefix) std::fprintf(poses.f, ",has_truth");
      for (const char* n : {"r00", "r01", "r02", "r10", "r11", "r12", "r20", "r21", "r22", "tx", "ty", "tz"})
        std::fprintf(poses.f, ",%s%s", prefix, n);
    }
    std::fprintf(poses.f, "\n");
  }

  std::vector<uint8_t> overlay(static_cast<size_t>(camera.width) * camera.height * 3);
  if (!a.video.empty()) {
    check(gridlight_video_writer_create(a.video.c_str(), camera.width, camera.height, a.fps, &h.video),
          "opening the video " + a.video);
  }
  std::vector<double> rotation_errors, position_errors;
  int tracked = 0, frames = 0, inliers = 0, window_frames = 0;
  int32_t state = GRIDLIGHT_TRACKING_INITIALIZING;
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  auto window_start = start;
  bool device_lost = false, stopped = false;
  double last_fps = 0.0;
  while (a.frames == 0 || frames < a.frames) {
    if (screen != nullptr && screen->poll() == UserRequest::kStop) {
      stopped = true;
      break;
    }
    const int32_t s = read_frame(h.source, 0, &view, &fi);
    if (s == GRIDLIGHT_ERROR_END_OF_STREAM) break;
    if (s == GRIDLIGHT_ERROR_DEVICE_LOST) {
      // A camera unplugged and plugged back in (or a USB reset) comes back under the same path:
      // try for 10 s, then give up. The map stays valid; the tracker relocalises by itself.
      std::fprintf(stderr, "gridlight-ar: %s; reconnecting...\n", gridlight_last_error_message());
      bool back = false;
      for (int attempt = 0; attempt < 10 && !back; ++attempt) {
        std::this_thread::sleep_for(std::chrono::seconds(1));
        back = gridlight_source_reopen(h.source) == GRIDLIGHT_OK;
      }
      if (back) {
        std::fprintf(stderr, "gridlight-ar: reconnected\n");
        continue;
      }
      std::fprintf(stderr, "gridlight-ar: the camera did not come back: %s\n", gridlight_last_error_message());
      device_lost = true;
      break;
    }
    check(s, "reading frame " + std::to_string(frames));
    gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
    check(gridlight_session_track(h.session, &view, &r), "tracking frame " + std::to_string(frames));
    if (h.recorder) check(gridlight_recorder_write(h.recorder, &view, &fi, &r), "recording frame " + std::to_string(frames));
    if (r.has_pose) {
      ++tracked;
      if (h.renderer) {
        check(gridlight_renderer_render(h.renderer, &camera, &r.cam_from_world, &view, overlay.data(), overlay.size(),
                                        camera.width * 3, GRIDLIGHT_PIXEL_BGR8),
              "drawing the overlay");
        const gridlight_image_view ov = {overlay.data(), camera.width, camera.height, camera.width * 3,
                                         GRIDLIGHT_PIXEL_BGR8, view.timestamp};
        if (write_overlays) {
          const std::string path = frame_path(a.out, "overlay", frames);
          check(gridlight_image_write(&ov, path.c_str()), "writing " + path);
        }
        if (h.video) check(gridlight_video_writer_write(h.video, &ov), "writing the video");
        if (windows.live) windows.live->show(ov);
      }
      if (fi.has_pose) {
        double ce[3], cg[3];
        centre(r.cam_from_world, ce);
        centre(fi.cam_from_world, cg);
        rotation_errors.push_back(rotation_error_deg(r.cam_from_world, fi.cam_from_world));
        position_errors.push_back(std::sqrt((ce[0] - cg[0]) * (ce[0] - cg[0]) + (ce[1] - cg[1]) * (ce[1] - cg[1]) +
                                            (ce[2] - cg[2]) * (ce[2] - cg[2])));
      }
    }
    if (!(r.has_pose && h.renderer)) {
      if (h.video) check(gridlight_video_writer_write(h.video, &view), "writing the video");
      if (windows.live) windows.live->show(view);
    }
    if (poses.f) {
      std::fprintf(poses.f, "%d,%.17g,%s,%s,%d,%.17g", frames, fi.timestamp, gridlight_tracking_state_string(r.state),
                   gridlight_tracking_reason_string(r.reason), r.inliers, r.rms_px);
      write_pose(poses.f, r.has_pose, r.cam_from_world);
      write_pose(poses.f, fi.has_pose, fi.cam_from_world);
      std::fprintf(poses.f, "\n");
    }
    ++frames;
    ++window_frames;
    state = r.state;
    inliers = r.inliers;
    const double window = std::chrono::duration<double>(clock::now() - window_start).count();
    if (window >= 1.0) last_fps = window_frames / window;
    if (windows.live) {
      const double fps = last_fps > 0 ? last_fps : (window > 0 ? window_frames / window : 0.0);
      windows.live->set_title(window_title(state, fps, inliers, frames));
    }
    if (window >= 1.0) {
      std::printf("frame %d: %s, %.1f fps, %d inliers%s%s\n", frames, gridlight_tracking_state_string(state),
                  window_frames / window, inliers, r.reason != GRIDLIGHT_REASON_NONE ? ", " : "",
                  r.reason != GRIDLIGHT_REASON_NONE ? gridlight_tracking_reason_string(r.reason) : "");
      std::fflush(stdout);
      window_start = clock::now();
      window_frames = 0;
    }
  }
  if (stopped) std::printf("window: closed after %d frames; finishing\n", frames);
  if (h.recorder) check(gridlight_recorder_finish(h.recorder), "finishing the recording");
  if (h.video) check(gridlight_video_writer_finish(h.video), "finishing the video " + a.video);
  const double seconds = std::chrono::duration<double>(clock::now() - start).count();
  std::printf("tracked %d of %d frames, %.1f fps overall, last state %s, %d inliers\n", tracked, frames,
              seconds > 0 ? frames / seconds : 0.0, gridlight_tracking_state_string(state), inliers);
  if (!rotation_errors.empty()) {
    std::printf("against the source's poses: median rotation error %.3f deg, median position error %.2f (rig units)\n",
                median(rotation_errors), median(position_errors));
  }
  if (h.renderer && write_overlays) std::printf("overlays: %s/overlay_NNNN.png\n", a.out.c_str());
  if (h.video) std::printf("video: %s (%d frames)\n", a.video.c_str(), frames);
  if (!a.record.empty()) std::printf("recording: %s (replay with --replay %s)\n", a.record.c_str(), a.record.c_str());
  if (device_lost) return 1;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = parse(argc, argv);
  try {
    if (args.list_displays) {
      Screen screen;
      std::printf("SDL video driver %s, %zu display(s):\n%s", screen.driver().c_str(), screen.displays().size(),
                  screen.describe_displays().c_str());
      return 0;
    }
    return run(args);
  } catch (const Failure& f) {
    std::fprintf(stderr, "gridlight-ar: %s\n", f.message.c_str());
    return 1;
  } catch (const WindowError& e) {
    std::fprintf(stderr, "gridlight-ar: %s\n", e.what());
    return 1;
  }
}
