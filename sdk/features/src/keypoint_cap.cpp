#include "keypoint_cap.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

namespace gridlight::surf_detail {
namespace {

bool stronger(const cv::KeyPoint& a, const cv::KeyPoint& b) {
  return std::make_tuple(-a.response, a.pt.y, a.pt.x, a.size) < std::make_tuple(-b.response, b.pt.y, b.pt.x, b.size);
}

}  // namespace

void cap_keypoints(std::vector<cv::KeyPoint>& keypoints, int max_keypoints, cv::Size image_size) {
  if (max_keypoints <= 0 || keypoints.size() <= static_cast<std::size_t>(max_keypoints)) return;
  const int per_side = std::clamp(static_cast<int>(std::sqrt(max_keypoints / 8.0)), 1, 16);
  const int n_cells = per_side * per_side;
  const int quota = max_keypoints / n_cells;

  std::vector<int> order(keypoints.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return stronger(keypoints[a], keypoints[b]); });

  auto cell_of = [&](const cv::KeyPoint& kp) {
    const int cx = std::clamp(static_cast<int>(kp.pt.x * per_side / std::max(1, image_size.width)), 0, per_side - 1);
    const int cy = std::clamp(static_cast<int>(kp.pt.y * per_side / std::max(1, image_size.height)), 0, per_side - 1);
    return cy * per_side + cx;
  };
  std::vector<int> taken_in_cell(n_cells, 0);
  std::vector<char> keep(keypoints.size(), 0);
  int kept = 0;
  for (int index : order) {
    int& taken = taken_in_cell[cell_of(keypoints[index])];
    if (taken < quota) {
      ++taken;
      keep[index] = 1;
      ++kept;
    }
  }
  for (int index : order) {
    if (kept >= max_keypoints) break;
    if (!keep[index]) {
      keep[index] = 1;
      ++kept;
    }
  }
  std::vector<cv::KeyPoint> survivors;
  survivors.reserve(max_keypoints);
  for (std::size_t i = 0; i < keypoints.size(); ++i)
    if (keep[i]) survivors.push_back(keypoints[i]);
  keypoints.swap(survivors);
}

}  // namespace gridlight::surf_detail
