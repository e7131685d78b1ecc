#include <algorithm>
#include <array>
#include <string>

#include "gridlight/core/error.hpp"
#include "gridlight/features/surf.hpp"

namespace gridlight {

namespace {

// One quarter turn of one row. The keypoint's frame turned by +90 degrees puts its new sub-region
// (x, y) of the 4x4 grid on the old one (3 - y, x), and its new axes u', v' on the old v, -u.
// (Found against descriptors recomputed at the turned angle: equal to 1e-11.)
void turn_once(const float* in, float* out, bool extended) {
  // Per value of a sub-region: the old value it takes and that value's sign.
  // 64: (sum u, sum v, sum |u|, sum |v|) -> (sum v, -sum u, sum |v|, sum |u|).
  static constexpr std::array<int, 4> kFrom4 = {1, 0, 3, 2};
  static constexpr std::array<float, 4> kSign4 = {1, -1, 1, 1};
  // 128: (u | v<0, |u| | v<0, u | v>=0, |u| | v>=0, v | u<0, |v| | u<0, v | u>=0, |v| | u>=0).
  // u' = v, v' = -u: "v' < 0" is "u > 0", "u' < 0" is "v < 0".
  static constexpr std::array<int, 8> kFrom8 = {6, 7, 4, 5, 0, 1, 2, 3};
  static constexpr std::array<float, 8> kSign8 = {1, 1, 1, 1, -1, 1, -1, 1};
  const int values = extended ? 8 : 4;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) {
      const float* from = in + ((x * 4) + (3 - y)) * values;
      float* to = out + (y * 4 + x) * values;
      for (int v = 0; v < values; ++v) {
        to[v] = extended ? kSign8[v] * from[kFrom8[v]] : kSign4[v] * from[kFrom4[v]];
      }
    }
}

}  // namespace

cv::Mat turn_surf_descriptors(const cv::Mat& descriptors, int quarter_turns) {
  if (descriptors.empty()) return cv::Mat(0, descriptors.cols, CV_32F);
  if (descriptors.type() != CV_32F || (descriptors.cols != 64 && descriptors.cols != 128)) {
    throw InvalidArgument("turn_surf_descriptors: need CV_32F rows of 64 or 128 floats (SURF), got " +
                          std::to_string(descriptors.cols) + " columns of " + cv::typeToString(descriptors.type()));
  }
  const int turns = ((quarter_turns % 4) + 4) % 4;
  const bool extended = descriptors.cols == 128;
  cv::Mat out = descriptors.clone();
  cv::Mat scratch(1, descriptors.cols, CV_32F);
  for (int r = 0; r < out.rows; ++r) {
    float* row = out.ptr<float>(r);
    for (int t = 0; t < turns; ++t) {
      turn_once(row, scratch.ptr<float>(), extended);
      std::copy(scratch.ptr<float>(), scratch.ptr<float>() + out.cols, row);
    }
  }
  return out;
}

}  // namespace gridlight
