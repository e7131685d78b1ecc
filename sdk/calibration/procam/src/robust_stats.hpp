#pragma once
// Median and MAD-based outlier thresholds shared by the calibration stages.
#include <algorithm>
#include <cmath>
#include <vector>

namespace gridlight::procam {

inline double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

// median + factor * sigma, sigma = 1.4826 * MAD (the Gaussian-consistent spread): errors are
// non-negative and skewed, so mean/stddev would let a few gross outliers hide each other.
inline double outlier_threshold(const std::vector<double>& values, double factor, double floor_value) {
  const double m = median(values);
  std::vector<double> dev;
  dev.reserve(values.size());
  for (double v : values) dev.push_back(std::abs(v - m));
  return std::max(floor_value, m + factor * 1.4826 * median(dev));
}

inline double rms(const std::vector<double>& errors) {
  if (errors.empty()) return 0.0;
  double s = 0.0;
  for (double e : errors) s += e * e;
  return std::sqrt(s / static_cast<double>(errors.size()));
}

}  // namespace gridlight::procam
