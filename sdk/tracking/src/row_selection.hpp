#pragma once
// Rows of a descriptor matrix, and items of a vector parallel to it, picked by index. Internal to
// gridlight_tracking (the map, the estimator's sign partitions and the tracker's keyframes all
// keep descriptors as rows beside their keypoints).

#include <opencv2/core.hpp>

#include <vector>

namespace gridlight::detail {

// A new matrix (never a view of `m`) with rows `rows` of `m`, in that order.
inline cv::Mat select_rows(const cv::Mat& m, const std::vector<int>& rows) {
  cv::Mat out(static_cast<int>(rows.size()), m.cols, m.type());
  for (std::size_t k = 0; k < rows.size(); ++k) m.row(rows[k]).copyTo(out.row(static_cast<int>(k)));
  return out;
}

template <class T>
std::vector<T> select_items(const std::vector<T>& items, const std::vector<int>& indices) {
  std::vector<T> out;
  out.reserve(indices.size());
  for (int i : indices) out.push_back(items[i]);
  return out;
}

}  // namespace gridlight::detail
