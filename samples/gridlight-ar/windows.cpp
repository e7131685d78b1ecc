#include "windows.h"

#include <cstdlib>
#include <cstring>
#include <string>

#ifdef GRIDLIGHT_AR_HAVE_SDL2
#include <SDL.h>
#endif

namespace gridlight_ar {

bool display_server_named() {
  for (const char* name : {"DISPLAY", "WAYLAND_DISPLAY"}) {
    const char* v = std::getenv(name);
    if (v != nullptr && *v != '\0') return true;
  }
  return false;
}

#ifdef GRIDLIGHT_AR_HAVE_SDL2

bool windows_built_in() { return true; }

namespace {

std::string sdl_error() {
  const char* e = SDL_GetError();
  return e != nullptr && *e != '\0' ? e : "no reason given";
}

// The source's pixel layout as an SDL texture format; GRAY8 has none and is expanded first.
Uint32 texture_format(int32_t pixel_format) {
  switch (pixel_format) {
    case GRIDLIGHT_PIXEL_BGR8: return SDL_PIXELFORMAT_BGR24;
    case GRIDLIGHT_PIXEL_RGB8: return SDL_PIXELFORMAT_RGB24;
    case GRIDLIGHT_PIXEL_RGBA8: return SDL_PIXELFORMAT_RGBA32;
    case GRIDLIGHT_PIXEL_YUYV: return SDL_PIXELFORMAT_YUY2;
    case GRIDLIGHT_PIXEL_GRAY8: return SDL_PIXELFORMAT_BGR24;
    default: return SDL_PIXELFORMAT_UNKNOWN;
  }
}

// One window with SDL's software renderer and a streaming texture that follows the frame size.
// Software, not OpenGL: libgridlight's renderer makes its own EGL context current on this thread,
// and SDL's GL renderer would keep drawing into whichever context is current without knowing it
// changed (the window stays black). A 640x480 blit costs little next to tracking.
struct Canvas {
  SDL_Window* window = nullptr;
  SDL_Renderer* renderer = nullptr;
  SDL_Texture* texture = nullptr;
  int tex_width = 0, tex_height = 0;
  Uint32 tex_format = SDL_PIXELFORMAT_UNKNOWN;
  std::vector<uint8_t> expanded;  // GRAY8 as BGR

  Canvas(const char* title, int x, int y, int w, int h, Uint32 flags) {
    window = SDL_CreateWindow(title, x, y, w, h, flags | SDL_WINDOW_HIDDEN);
    if (window == nullptr) throw WindowError(std::string("SDL_CreateWindow: ") + sdl_error());
    renderer = SDL_CreateRenderer(window, -1, SDL_RENDERER_SOFTWARE);
    if (renderer == nullptr) {
      const std::string e = sdl_error();
      SDL_DestroyWindow(window);
      throw WindowError("SDL_CreateRenderer (software): " + e);
    }
  }
  ~Canvas() {
    if (texture) SDL_DestroyTexture(texture);
    SDL_DestroyRenderer(renderer);
    SDL_DestroyWindow(window);
  }
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  void upload(const gridlight_image_view& v) {
    const Uint32 format = texture_format(v.pixel_format);
    if (format == SDL_PIXELFORMAT_UNKNOWN) {
      throw WindowError("cannot show pixel format " + std::to_string(v.pixel_format) + " in a window");
    }
    if (v.data == nullptr || v.width <= 0 || v.height <= 0) throw WindowError("an empty image to show");
    if (texture == nullptr || tex_width != v.width || tex_height != v.height || tex_format != format) {
      if (texture) SDL_DestroyTexture(texture);
      texture = SDL_CreateTexture(renderer, format, SDL_TEXTUREACCESS_STREAMING, v.width, v.height);
      if (texture == nullptr) throw WindowError(std::string("SDL_CreateTexture: ") + sdl_error());
      tex_width = v.width;
      tex_height = v.height;
      tex_format = format;
    }
    const void* pixels = v.data;
    int pitch = v.stride_bytes;
    if (v.pixel_format == GRIDLIGHT_PIXEL_GRAY8) {
      expanded.resize(static_cast<size_t>(v.width) * v.height * 3);
      for (int y = 0; y < v.height; ++y) {
        const uint8_t* src = static_cast<const uint8_t*>(v.data) + static_cast<size_t>(y) * v.stride_bytes;
        uint8_t* dst = expanded.data() + static_cast<size_t>(y) * v.width * 3;
        for (int x = 0; x < v.width; ++x) dst[3 * x] = dst[3 * x + 1] = dst[3 * x + 2] = src[x];
      }
      pixels = expanded.data();
      pitch = v.width * 3;
    }
    if (SDL_UpdateTexture(texture, nullptr, pixels, pitch) != 0) {
      throw WindowError(std::string("SDL_UpdateTexture: ") + sdl_error());
    }
  }

  void draw(bool with_texture, Uint8 grey) {
    SDL_SetRenderDrawColor(renderer, grey, grey, grey, 255);
    SDL_RenderClear(renderer);
    if (with_texture && texture != nullptr && SDL_RenderCopy(renderer, texture, nullptr, nullptr) != 0) {
      throw WindowError(std::string("SDL_RenderCopy: ") + sdl_error());
    }
    SDL_RenderPresent(renderer);
  }
};

}  // namespace

struct Screen::Impl {
  std::string driver;
};

Screen::Screen() : impl_(std::make_unique<Impl>()) {
  // Ctrl-C keeps ending the run at once, as without a window: SDL's own handler would only queue
  // a quit event, which nobody reads during the scan.
  SDL_SetHint(SDL_HINT_NO_SIGNAL_HANDLERS, "1");
  // The projector window must stay up while the user clicks the terminal on the other display.
  SDL_SetHint(SDL_HINT_VIDEO_MINIMIZE_ON_FOCUS_LOSS, "0");
  // A screen saver blanking the projector mid-session would break the tracking's lighting.
  SDL_SetHint(SDL_HINT_VIDEO_ALLOW_SCREENSAVER, "0");
  // Not even behind the software renderer: SDL would put the window's surface in an OpenGL
  // texture, with the same clash with libgridlight's EGL context (see Canvas).
  SDL_SetHint(SDL_HINT_FRAMEBUFFER_ACCELERATION, "0");

  std::vector<std::string> candidates;
  std::string tried;
  const char* forced = std::getenv("SDL_VIDEODRIVER");
  if (forced != nullptr && *forced != '\0') {
    candidates.push_back(forced);
  } else {
    // SDL's own fallback ends at its offscreen driver, which "succeeds" with nothing on screen:
    // only drivers that reach a display count.
    const char* x11 = std::getenv("DISPLAY");
    const char* wayland = std::getenv("WAYLAND_DISPLAY");
    if (x11 && *x11) candidates.push_back("x11");
    else tried += "x11 (DISPLAY is not set); ";
    if (wayland && *wayland) candidates.push_back("wayland");
    else tried += "wayland (WAYLAND_DISPLAY is not set); ";
    candidates.push_back("kmsdrm");
  }
  for (const std::string& name : candidates) {
    SDL_SetHint(SDL_HINT_VIDEODRIVER, name.c_str());
    if (SDL_InitSubSystem(SDL_INIT_VIDEO) == 0) {
      const char* current = SDL_GetCurrentVideoDriver();
      impl_->driver = current ? current : name;
      if (SDL_GetNumVideoDisplays() >= 1) return;
      tried += name + " (no displays); ";
      SDL_QuitSubSystem(SDL_INIT_VIDEO);
      continue;
    }
    tried += name + " (" + sdl_error() + "); ";
  }
  SDL_Quit();
  if (tried.size() >= 2) tried.resize(tried.size() - 2);
  throw WindowError("no display to open a window on; SDL video drivers tried: " + tried +
                    (forced && *forced ? " (SDL_VIDEODRIVER is set)" : ""));
}

Screen::~Screen() {
  SDL_QuitSubSystem(SDL_INIT_VIDEO);
  SDL_Quit();
}

std::string Screen::driver() const { return impl_->driver; }

std::vector<DisplayInfo> Screen::displays() const {
  std::vector<DisplayInfo> out;
  const int n = SDL_GetNumVideoDisplays();
  for (int i = 0; i < n; ++i) {
    DisplayInfo d;
    d.index = i;
    const char* name = SDL_GetDisplayName(i);
    d.name = name ? name : "?";
    SDL_Rect r{};
    if (SDL_GetDisplayBounds(i, &r) == 0) {
      d.x = r.x;
      d.y = r.y;
      d.width = r.w;
      d.height = r.h;
    }
    SDL_DisplayMode m{};
    if (SDL_GetDesktopDisplayMode(i, &m) == 0) d.refresh_hz = m.refresh_rate;
    out.push_back(d);
  }
  return out;
}

std::string Screen::describe_displays() const {
  std::string s;
  for (const DisplayInfo& d : displays()) {
    s += "  " + std::to_string(d.index) + ": " + d.name + ", " + std::to_string(d.width) + "x" +
         std::to_string(d.height) + " at (" + std::to_string(d.x) + "," + std::to_string(d.y) + ")" +
         (d.refresh_hz > 0 ? ", " + std::to_string(d.refresh_hz) + " Hz" : "") + "\n";
  }
  return s;
}

UserRequest Screen::poll() {
  UserRequest request = UserRequest::kNone;
  SDL_Event e;
  while (SDL_PollEvent(&e)) {
    if (e.type == SDL_QUIT || (e.type == SDL_WINDOWEVENT && e.window.event == SDL_WINDOWEVENT_CLOSE)) {
      request = UserRequest::kStop;
    } else if (e.type == SDL_KEYDOWN) {
      const SDL_Keycode k = e.key.keysym.sym;
      if (k == SDLK_ESCAPE) request = UserRequest::kStop;
      else if ((k == SDLK_RETURN || k == SDLK_KP_ENTER || k == SDLK_SPACE) && request == UserRequest::kNone)
        request = UserRequest::kContinue;
    }
  }
  return request;
}

struct PatternWindow::Impl {
  std::unique_ptr<Canvas> canvas;
  int display = 0;
  int width = 0, height = 0;

  void present(bool with_texture, Uint8 grey, int latency_ms, int timeout_ms) {
    SDL_ShowWindow(canvas->window);
    SDL_RaiseWindow(canvas->window);
    const Uint32 start = SDL_GetTicks();
    // The display server maps the window and (with a window manager) makes it full screen
    // asynchronously: draw until it is shown at the display's size, or the timeout.
    for (;;) {
      SDL_PumpEvents();
      canvas->draw(with_texture, grey);
      int w = 0, h = 0;
      SDL_GetWindowSize(canvas->window, &w, &h);
      const bool shown = (SDL_GetWindowFlags(canvas->window) & SDL_WINDOW_SHOWN) != 0;
      if (shown && w == width && h == height) break;
      if (SDL_GetTicks() - start > static_cast<Uint32>(timeout_ms)) {
        if (!shown) throw WindowError("the pattern window on display " + std::to_string(display) + " was not shown");
        break;  // shown at another size (a window manager's choice): the pattern is stretched to it
      }
      SDL_Delay(10);
    }
    // SDL 2 places windows by desktop position: displays that are separate X screens (all at
    // (0,0)) all land on the first. Better a clear error than the pattern on the wrong screen.
    const int at = SDL_GetWindowDisplayIndex(canvas->window);
    if (at >= 0 && at != display) {
      throw WindowError("the pattern window opened on display " + std::to_string(at) + ", not on display " +
                        std::to_string(display) +
                        ": SDL reaches only displays that are parts of one desktop (e.g. xrandr --output "
                        "PROJECTOR --right-of SCREEN), not separate X screens");
    }
    // The frame is with the display server now; the projector itself lags by a frame or more.
    SDL_Delay(static_cast<Uint32>(latency_ms));
    canvas->draw(with_texture, grey);
  }
};

PatternWindow::PatternWindow(Screen& screen, int display) : impl_(std::make_unique<Impl>()) {
  const int n = SDL_GetNumVideoDisplays();
  if (display < 0 || display >= n) {
    throw WindowError("there is no display " + std::to_string(display) + " for the projector; the " +
                      std::to_string(n) + " display(s) of SDL's " + screen.driver() + " driver are:\n" +
                      screen.describe_displays() + "(pick one with --projector-display N)");
  }
  SDL_Rect r{};
  if (SDL_GetDisplayBounds(display, &r) != 0) {
    throw WindowError("display " + std::to_string(display) + ": SDL_GetDisplayBounds: " + sdl_error());
  }
  impl_->display = display;
  impl_->width = r.w;
  impl_->height = r.h;
  impl_->canvas = std::make_unique<Canvas>("gridlight-ar pattern", SDL_WINDOWPOS_UNDEFINED_DISPLAY(display),
                                           SDL_WINDOWPOS_UNDEFINED_DISPLAY(display), r.w, r.h,
                                           SDL_WINDOW_BORDERLESS | SDL_WINDOW_FULLSCREEN_DESKTOP);
}

PatternWindow::~PatternWindow() = default;

void PatternWindow::show(const gridlight_image_view& image, int latency_ms, int timeout_ms) {
  impl_->canvas->upload(image);
  impl_->present(true, 0, latency_ms, timeout_ms);
}

void PatternWindow::show_white(int latency_ms, int timeout_ms) { impl_->present(false, 255, latency_ms, timeout_ms); }

int PatternWindow::width() const { return impl_->width; }
int PatternWindow::height() const { return impl_->height; }

struct LiveWindow::Impl {
  std::unique_ptr<Canvas> canvas;
  int display = 0;
  int width = 0, height = 0;  // of the frames shown so far
};

LiveWindow::LiveWindow(Screen& screen, const std::string& title, int display) : impl_(std::make_unique<Impl>()) {
  const int n = SDL_GetNumVideoDisplays();
  if (display < 0 || display >= n) {
    throw WindowError("there is no display " + std::to_string(display) + " for the live window; the displays are:\n" +
                      screen.describe_displays());
  }
  impl_->display = display;
  impl_->canvas = std::make_unique<Canvas>(title.c_str(), SDL_WINDOWPOS_CENTERED_DISPLAY(display),
                                           SDL_WINDOWPOS_CENTERED_DISPLAY(display), 640, 480, SDL_WINDOW_RESIZABLE);
}

LiveWindow::~LiveWindow() = default;

void LiveWindow::show(const gridlight_image_view& frame) {
  impl_->canvas->upload(frame);
  if (frame.width != impl_->width || frame.height != impl_->height) {
    // Letterboxed scaling: the frame keeps its aspect whatever size the user gives the window.
    if (SDL_RenderSetLogicalSize(impl_->canvas->renderer, frame.width, frame.height) != 0) {
      throw WindowError(std::string("SDL_RenderSetLogicalSize: ") + sdl_error());
    }
    if (impl_->width == 0) {
      SDL_SetWindowSize(impl_->canvas->window, frame.width, frame.height);
      SDL_SetWindowPosition(impl_->canvas->window, SDL_WINDOWPOS_CENTERED_DISPLAY(impl_->display),
                            SDL_WINDOWPOS_CENTERED_DISPLAY(impl_->display));
      SDL_ShowWindow(impl_->canvas->window);
    }
    impl_->width = frame.width;
    impl_->height = frame.height;
  }
  impl_->canvas->draw(true, 0);
}

void LiveWindow::set_title(const std::string& title) { SDL_SetWindowTitle(impl_->canvas->window, title.c_str()); }

#else  // no SDL2

bool windows_built_in() { return false; }

namespace {
[[noreturn]] void unavailable() {
  throw WindowError(
      "windows are unavailable in this build of gridlight-ar (built without SDL2: install libsdl2-dev and "
      "rebuild); run with --headless to write PNGs instead");
}
}  // namespace

struct Screen::Impl {};
Screen::Screen() { unavailable(); }
Screen::~Screen() = default;
std::string Screen::driver() const { return {}; }
std::vector<DisplayInfo> Screen::displays() const { return {}; }
std::string Screen::describe_displays() const { return {}; }
UserRequest Screen::poll() { return UserRequest::kNone; }

struct PatternWindow::Impl {};
PatternWindow::PatternWindow(Screen&, int) { unavailable(); }
PatternWindow::~PatternWindow() = default;
void PatternWindow::show(const gridlight_image_view&, int, int) { unavailable(); }
void PatternWindow::show_white(int, int) { unavailable(); }
int PatternWindow::width() const { return 0; }
int PatternWindow::height() const { return 0; }

struct LiveWindow::Impl {};
LiveWindow::LiveWindow(Screen&, const std::string&, int) { unavailable(); }
LiveWindow::~LiveWindow() = default;
void LiveWindow::show(const gridlight_image_view&) { unavailable(); }
void LiveWindow::set_title(const std::string&) { unavailable(); }

#endif

}  // namespace gridlight_ar
