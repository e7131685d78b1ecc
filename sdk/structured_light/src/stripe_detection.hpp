#pragma once
// Stages 1-2 of the decoder: ridge filtering and linking of stripe centre samples into curves.
// Internal to gridlight_structured_light.

#include <opencv2/core.hpp>

#include <vector>

namespace gridlight::detail {

struct StripeSample {
  float along = 0;    // coordinate along the stripe (y for vertical stripes), integer-valued
  float across = 0;   // sub-pixel coordinate across the stripe (x for vertical stripes)
  float strength = 0;
  cv::Vec3f colour;   // BGR of the stripe centre minus the darker side's background
  bool clean = true;  // false near a crossing (the other family's colour shows there)
};

// One stripe curve: samples in increasing `along`, at most one per along-coordinate.
struct StripeCurve {
  std::vector<StripeSample> samples;
  int label = -1;           // colour label 1..8 after classification, -1 unknown
  float label_votes = 0.0f; // fraction of clean samples voting for `label`
  cv::Vec3f mean_colour;    // mean background-subtracted BGR of the clean samples
  float hue = -1.0f;        // hue of mean_colour in degrees, -1 when it has too little chroma

  // Across-coordinate at `along` by linear interpolation between samples (extrapolated by the end
  // slope up to `extend` beyond the ends); false outside.
  bool across_at(float along, float extend, float& across) const;
};

struct RidgeImages {
  cv::Mat across;  // CV_32F: -(second derivative across the stripe), scale-normalised, 8-bit levels
  cv::Mat along;   // CV_32F: |second derivative along the stripe|
  cv::Mat gray;    // CV_32F brightness max(B,G,R), lightly smoothed, same orientation
  cv::Mat bgr;     // CV_8UC3 frame, in the same orientation
  cv::Mat mask;    // CV_8UC1 or empty
  // CV_8UC1, non-zero where the wide scale's response wins (stripes a few times wider than the
  // fine scale expects: close surfaces, defocus); empty when only one scale was computed.
  cv::Mat wide;
};

struct StripeDetectionParams {
  double min_strength = 1.5;
  double relative_strength = 0.12;
  int local_window = 31;
  double anisotropy = 1.0;
  int max_gap = 6;
  double link_tolerance = 1.8;
  int min_samples = 6;
  int background_offset = 3;  // px beside the stripe where background is read
  // A stripe is brighter than BOTH sides by at least this times its ridge strength. The second
  // derivative alone also fires on the bright side of every step edge (printed squares, object
  // outlines); the two-sided test removes those.
  double symmetry = 1.0;
  // Fragments are also joined when lines fitted to the last / first `join_fit_samples` of each
  // meet within `join_fit_tolerance` px with slopes within `join_fit_max_slope_diff`:
  // on a steeply slanted stripe the slope of the last few samples is too noisy to bridge the
  // gap a crossing leaves, and the fragments between crossings stayed apart (sweep 13's box top).
  // The lines are fitted without the `join_fit_skip` samples nearest the gap and must meet in
  // its middle: next to a wide stripe of the other family (a surface slanted to the projector)
  // a stripe's last samples bend towards it, and fits through them missed each other by 1.5-3 px
  // (sweep 13's box top: 90.4 -> 94.3% found). 2 rather than 3: the calibration's held-out
  // projector prediction is 1.939 px with 2 (as with 0), 1.996 px with 3.
  int join_fit_samples = 10;
  double join_fit_tolerance = 1.0;
  double join_fit_max_slope_diff = 0.15;
  int join_fit_skip = 2;
};

// Ridge images for both families from a BGR frame: vertical stripes use d2/dx2 and horizontal
// stripes d2/dy2; the horizontal family's images are transposed so both are detected as
// "vertical" by detect_stripes.
// `wide_sigma` > 0 adds a second, coarser scale: where its scale-normalised response exceeds
// `wide_ratio` times the fine one, the coarse response is used (see RidgeImages::wide).
void compute_ridges(const cv::Mat& bgr, const cv::Mat& mask, double sigma, RidgeImages& vertical,
                    RidgeImages& horizontal_transposed, double wide_sigma = 0.0, double wide_ratio = 1.5);

// Curves of stripes running along the image's y axis (use the transposed images for horizontal
// stripes; the curve coordinates are then in the transposed frame: along = x, across = y).
std::vector<StripeCurve> detect_stripes(const RidgeImages& ridges, const StripeDetectionParams& params,
                                        int* sample_count = nullptr);

}  // namespace gridlight::detail
