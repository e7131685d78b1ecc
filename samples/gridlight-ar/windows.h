// gridlight-ar's on-screen windows (SDL2): the full-screen pattern on the projector's display and
// the live overlay. Only the sample uses SDL2, and only for these windows; the frames they show
// come from the C API. Without SDL2 at build time this still compiles: every entry point says that
// windows are unavailable in this build.
#pragma once

#include <gridlight/gridlight.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace gridlight_ar {

// A window could not be opened or shown; the message says what was tried.
struct WindowError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct DisplayInfo {
  int index = 0;
  std::string name;
  int x = 0, y = 0, width = 0, height = 0;  // desktop bounds
  int refresh_hz = 0;                       // 0: unknown
};

// True when this build has SDL2 (windows possible at all).
bool windows_built_in();

// True when the environment names a display server (DISPLAY or WAYLAND_DISPLAY non-empty): the
// automatic choice of a live window looks no further than this, so a headless run never touches
// SDL and prints exactly what it did before windows existed.
bool display_server_named();

// What a user event asked for, as seen by Screen::poll.
enum class UserRequest { kNone, kContinue, kStop };

// The SDL video subsystem. One per process; the windows borrow it.
class Screen {
 public:
  // Starts SDL video with a real driver (x11, wayland or kmsdrm; SDL's offscreen and dummy drivers
  // do not count as a display). Throws WindowError naming each driver tried and why it failed.
  Screen();
  ~Screen();
  Screen(const Screen&) = delete;
  Screen& operator=(const Screen&) = delete;

  std::string driver() const;
  std::vector<DisplayInfo> displays() const;
  // "0: name 1920x1080 at (0,0), 60 Hz" lines, for errors and --list-displays.
  std::string describe_displays() const;

  // Handles pending events: Esc, or closing any window, asks to stop; Enter or space in a window
  // asks to continue (as Enter on the terminal does).
  UserRequest poll();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A borderless full-screen window on one display, for the projector.
class PatternWindow {
 public:
  // Throws WindowError listing the displays when `display` is not one of them.
  PatternWindow(Screen& screen, int display);
  ~PatternWindow();
  PatternWindow(const PatternWindow&) = delete;
  PatternWindow& operator=(const PatternWindow&) = delete;

  // Shows the image stretched to the whole display and returns once the display server has it
  // on screen (window mapped, exposed and the frame presented), plus `latency_ms` for the
  // projector itself. Throws WindowError if the window is not shown within `timeout_ms`.
  void show(const gridlight_image_view& image, int latency_ms = 100, int timeout_ms = 3000);
  // Plain white, for the reference frame and the tracking that follows (the reference frame's
  // lighting).
  void show_white(int latency_ms = 100, int timeout_ms = 3000);
  int width() const;
  int height() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A resizable window that shows frames scaled to fit, aspect kept.
class LiveWindow {
 public:
  // Centred on `display`; hidden until the first frame, which sets its size. Throws WindowError
  // listing the displays when `display` is not one of them.
  LiveWindow(Screen& screen, const std::string& title, int display);
  ~LiveWindow();
  LiveWindow(const LiveWindow&) = delete;
  LiveWindow& operator=(const LiveWindow&) = delete;

  // Shows one frame (GRAY8, BGR8, RGB8, RGBA8 or YUYV). Throws WindowError on a format it cannot
  // show or an SDL failure.
  void show(const gridlight_image_view& frame);
  void set_title(const std::string& title);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gridlight_ar
