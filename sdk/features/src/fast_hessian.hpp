#pragma once
// Fast-Hessian detector (Bay et al. 2008, section 3): box-filter Hessian determinants on the
// integral image, 3x3x3 non-maximum suppression, quadratic sub-pixel / sub-scale refinement.

#include <opencv2/core.hpp>

#include <vector>

#include "integral_image.hpp"

namespace gridlight::surf_detail {

struct DetectorParams {
  float threshold = 100.f;
  int n_octaves = 4;
  int n_octave_layers = 3;
  int threads = 1;
};

// Scratch memory kept between calls.
struct DetectorWorkspace {
  IntegralImage octave_integral;
  std::vector<float> maps;  // the inner layers' response maps of one octave
};

// Appends keypoints (pt, size, response, octave, class_id; angle = -1) in a fixed order: octave,
// layer, row, column.
void detect_fast_hessian(const IntegralImage& ii, const DetectorParams& params, DetectorWorkspace& workspace,
                         std::vector<cv::KeyPoint>& keypoints);

// Side in pixels of the filter of `layer` in `octave`: (9 + 6 * layer) * 2^octave.
inline int filter_side(int octave, int layer) { return (9 + 6 * layer) << octave; }

}  // namespace gridlight::surf_detail
