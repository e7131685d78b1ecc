#pragma once
// The one-shot colour-grid pattern (shared/data/procam/PATTERN.md) and its descriptor.
//
// The descriptor is the single source of truth for the pattern geometry: the renderer draws from
// it, it is saved beside every rendered PNG, and the decoder reads it back to turn stripe indices
// into projector pixels. Nothing else in Gridlight recomputes stripe positions.
//
// Conventions: stripe centres are stored 0-based (OpenCV pixels); PATTERN.md and the rig-a
// calibration files count 1-based (x(i) = 12 + sx * i), so 0-based centre = 11 + sx * i.

#include <opencv2/core.hpp>

#include <array>
#include <string>
#include <vector>

namespace gridlight {

// De Bruijn sequence B(4, 3) closed into a linear sequence: 66 symbols 1..4, every window of 3
// consecutive symbols distinct.
const std::vector<int>& colour_grid_sequence();

enum class PatternVariant {
  kDense,    // canvas == projector image: all 66 x 66 nodes are projected
  kCropped,  // canvas 1920 wide (projector aspect), only its top-left projector-sized part shown
};

const char* to_string(PatternVariant variant);

struct PatternDescriptor {
  PatternVariant variant = PatternVariant::kDense;
  cv::Size projector_size;  // the image actually sent to the projector
  cv::Size canvas_size;     // the image the stripes are laid out on (== projector_size when dense)
  int margin = 10;
  int stripe_width = 3;
  int spacing_x = 0;  // floor((canvas W - 22) / 65)
  int spacing_y = 0;
  float brightness = 1.0f;            // projector brightness factor applied to the colours
  std::vector<int> sequence;          // symbols 1..4, one per stripe index
  std::array<cv::Vec3f, 8> colours;   // RGB 0..1 of labels 1..8 (index label-1), before brightness
  std::vector<double> col_centres;    // 0-based x of vertical stripe i (all 66, some maybe off-image)
  std::vector<double> row_centres;    // 0-based y of horizontal stripe j
  int visible_cols = 0;  // vertical stripes 0..visible_cols-1 lie wholly inside the projector image
  int visible_rows = 0;

  // Colour label of vertical stripe i (2*s(i): 2,4,6,8) and of horizontal stripe j (2*s(j)-1).
  int vertical_label(int i) const { return 2 * sequence.at(i); }
  int horizontal_label(int j) const { return 2 * sequence.at(j) - 1; }
  // 8-bit BGR of a colour label as rendered (brightness applied, rounded half up like MATLAB).
  cv::Vec3b label_bgr(int label) const;
  // 0-based projector pixel of node (col, row).
  cv::Point2d projector_pixel(int col, int row) const;
  // Nearest stripe index to a 0-based projector coordinate, or -1 when farther than half a spacing.
  int col_of_x(double x) const;
  int row_of_y(double y) const;

  // Throws InvalidArgument naming the inconsistent field.
  void check() const;
};

// The canvas the cropped variant lays stripes on: 1920 wide with the projector's aspect ratio
// (1920 x 1440 for 800 x 600), never smaller than the projector.
cv::Size cropped_canvas_size(cv::Size projector_size);

// Descriptor for a projector; canvas empty or equal to the projector -> dense, else cropped.
// Throws InvalidArgument when the canvas is smaller than the projector or too small for 66 stripes.
PatternDescriptor make_pattern(cv::Size projector_size, cv::Size canvas_size = {}, float brightness = 1.0f);

// The projector image (CV_8UC3, BGR): black background, vertical stripes then horizontal stripes on
// top, each 3 px wide, colours rounded to 8 bits half up (0.75 -> 191, 0.25 -> 64, 0.5 -> 128).
cv::Mat render_pattern(const PatternDescriptor& pattern);

// Descriptor file (cv::FileStorage YAML/XML/JSON by extension). Loading validates every field and
// throws FileError naming the key.
void save_pattern_descriptor(const std::string& path, const PatternDescriptor& pattern);
PatternDescriptor load_pattern_descriptor(const std::string& path);
// "out/pattern.png" -> "out/pattern.yml": where the descriptor of a rendered pattern lives.
std::string descriptor_path_for(const std::string& image_path);

}  // namespace gridlight
