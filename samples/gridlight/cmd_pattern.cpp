// gridlight pattern: renders the colour-grid pattern for a projector and writes its descriptor
// (the decoder's source of truth for stripe positions) beside it.

#include <cstdio>

#include "cli_util.hpp"
#include "command_registry.hpp"
#include "gridlight/structured_light/pattern.hpp"

namespace gridlight::cli {
namespace {

struct PatternArgs {
  std::string projector;
  std::string canvas;
  std::string out;
  float brightness = 1.0f;
};

int run_pattern(const PatternArgs& a) {
  const cv::Size projector = parse_size(a.projector, "--projector");
  const cv::Size canvas = a.canvas.empty() ? cv::Size() : parse_size(a.canvas, "--canvas");
  const PatternDescriptor pattern = make_pattern(projector, canvas, a.brightness);
  write_image(a.out, render_pattern(pattern));
  const std::string descriptor = descriptor_path_for(a.out);
  save_pattern_descriptor(descriptor, pattern);
  std::printf("%s: %dx%d %s pattern (canvas %dx%d, spacing %dx%d px, %dx%d stripes visible); descriptor %s\n",
              a.out.c_str(), projector.width, projector.height, to_string(pattern.variant), pattern.canvas_size.width,
              pattern.canvas_size.height, pattern.spacing_x, pattern.spacing_y, pattern.visible_cols, pattern.visible_rows,
              descriptor.c_str());
  return 0;
}

const Registration registration("pattern", [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<PatternArgs>();
  CLI::App* sub = app.add_subcommand("pattern", "render the colour-grid pattern for a projector");
  sub->add_option("--projector", args->projector, "projector image size WxH, e.g. 800x600")->required();
  sub->add_option("--canvas", args->canvas,
                  "canvas WxH the stripes are laid out on (cropped variant, e.g. 1920x1440); default: the projector size (dense)");
  sub->add_option("--brightness", args->brightness, "projector brightness factor (0, 1]")->capture_default_str()->check(CLI::Range(0.01f, 1.0f));
  sub->add_option("--out", args->out, "output PNG; the descriptor goes beside it as .yml")->required();
  return [args]() { return run_pattern(*args); };
});

}  // namespace
}  // namespace gridlight::cli
