#include "gridlight/features/evaluation.hpp"

#include <opencv2/features2d.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "gridlight/core/error.hpp"

namespace gridlight {
namespace {

bool inside(const cv::Point2d& p, cv::Size size) {
  return p.x >= 0.0 && p.y >= 0.0 && p.x < size.width && p.y < size.height;
}

// sqrt|det J| of the homography at p: how much it scales lengths there.
double linear_scale_at(const cv::Matx33d& h, const cv::Point2d& p) {
  const double w = h(2, 0) * p.x + h(2, 1) * p.y + h(2, 2);
  const double x = (h(0, 0) * p.x + h(0, 1) * p.y + h(0, 2)) / w;
  const double y = (h(1, 0) * p.x + h(1, 1) * p.y + h(1, 2)) / w;
  const double j00 = (h(0, 0) - x * h(2, 0)) / w, j01 = (h(0, 1) - x * h(2, 1)) / w;
  const double j10 = (h(1, 0) - y * h(2, 0)) / w, j11 = (h(1, 1) - y * h(2, 1)) / w;
  return std::sqrt(std::abs(j00 * j11 - j01 * j10));
}

// Buckets points on a square grid so neighbour queries touch a few cells, not every point.
class PointGrid {
 public:
  PointGrid(const std::vector<cv::Point2d>& points, double cell) : cell_(cell) {
    for (int i = 0; i < static_cast<int>(points.size()); ++i) cells_[key(points[i])].push_back(i);
  }
  template <class Fn>
  void for_each_near(const cv::Point2d& p, Fn&& fn) const {
    const long cx = cell_index(p.x), cy = cell_index(p.y);
    for (long dy = -1; dy <= 1; ++dy)
      for (long dx = -1; dx <= 1; ++dx) {
        const auto it = cells_.find(pack(cx + dx, cy + dy));
        if (it == cells_.end()) continue;
        for (int i : it->second) fn(i);
      }
  }

 private:
  long cell_index(double v) const { return static_cast<long>(std::floor(v / cell_)); }
  static unsigned long long pack(long x, long y) {
    return (static_cast<unsigned long long>(x) << 32) ^ (static_cast<unsigned long long>(y) & 0xffffffffull);
  }
  unsigned long long key(const cv::Point2d& p) const { return pack(cell_index(p.x), cell_index(p.y)); }
  double cell_;
  std::unordered_map<unsigned long long, std::vector<int>> cells_;
};

}  // namespace

cv::Point2d apply_homography(const cv::Matx33d& h, const cv::Point2d& p) {
  const double w = h(2, 0) * p.x + h(2, 1) * p.y + h(2, 2);
  return {(h(0, 0) * p.x + h(0, 1) * p.y + h(0, 2)) / w, (h(1, 0) * p.x + h(1, 1) * p.y + h(1, 2)) / w};
}

double repeatability_percent(const std::vector<cv::KeyPoint>& keypoints1, cv::Size size1,
                             const std::vector<cv::KeyPoint>& keypoints2, cv::Size size2, const cv::Matx33d& h12,
                             const PairProtocol& protocol) {
  const cv::Matx33d h21 = h12.inv();
  // Visible keypoints of image 2, in image 2's coordinates.
  std::vector<int> visible2;
  std::vector<cv::Point2d> points2;
  for (int j = 0; j < static_cast<int>(keypoints2.size()); ++j) {
    const cv::Point2d q(keypoints2[j].pt.x, keypoints2[j].pt.y);
    if (!inside(apply_homography(h21, q), size1)) continue;
    visible2.push_back(j);
    points2.push_back(q);
  }
  const PointGrid grid(points2, std::max(1.0, protocol.repeat_distance_px));
  const double max_d2 = protocol.repeat_distance_px * protocol.repeat_distance_px;
  std::vector<char> repeated2(visible2.size(), 0);
  int visible1 = 0, repeated1 = 0;
  for (const cv::KeyPoint& kp : keypoints1) {
    const cv::Point2d p(kp.pt.x, kp.pt.y);
    const cv::Point2d projected = apply_homography(h12, p);
    if (!inside(projected, size2)) continue;
    ++visible1;
    const double size = kp.size * linear_scale_at(h12, p);
    bool repeats = false;
    grid.for_each_near(projected, [&](int v) {
      const cv::Point2d d = points2[v] - projected;
      if (d.dot(d) > max_d2) return;
      const double other = keypoints2[visible2[v]].size;
      if (std::max(size, other) > protocol.repeat_size_ratio * std::min(size, other)) return;
      repeats = true;
      repeated2[v] = 1;
    });
    repeated1 += repeats ? 1 : 0;
  }
  const int visible = std::min(visible1, static_cast<int>(visible2.size()));
  if (visible == 0) return 0.0;
  const int repeated2_count = static_cast<int>(std::count(repeated2.begin(), repeated2.end(), 1));
  return 100.0 * std::min(repeated1, repeated2_count) / visible;
}

PairScore evaluate_pair(const std::vector<cv::KeyPoint>& keypoints1, const cv::Mat& descriptors1, cv::Size size1,
                        const std::vector<cv::KeyPoint>& keypoints2, const cv::Mat& descriptors2, cv::Size size2,
                        const cv::Matx33d& h12, int norm, const PairProtocol& protocol) {
  PairScore score;
  score.keypoints1 = static_cast<int>(keypoints1.size());
  score.keypoints2 = static_cast<int>(keypoints2.size());
  score.repeatability_percent = repeatability_percent(keypoints1, size1, keypoints2, size2, h12, protocol);
  if (descriptors1.rows < 1 || descriptors2.rows < 2) return score;
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(norm).knnMatch(descriptors1, descriptors2, knn, 2);
  const double max_d2 = protocol.correct_distance_px * protocol.correct_distance_px;
  for (const auto& pair : knn) {
    if (pair.size() < 2 || !(pair[0].distance < protocol.ratio_test * pair[1].distance)) continue;
    ++score.matches;
    const cv::KeyPoint& a = keypoints1[pair[0].queryIdx];
    const cv::KeyPoint& b = keypoints2[pair[0].trainIdx];
    const cv::Point2d d = apply_homography(h12, {a.pt.x, a.pt.y}) - cv::Point2d(b.pt.x, b.pt.y);
    if (d.dot(d) <= max_d2) ++score.correct;
  }
  score.precision_percent = score.matches > 0 ? 100.0 * score.correct / score.matches : 0.0;
  return score;
}

const std::vector<std::string>& oxford_sets() {
  static const std::vector<std::string> sets = {"bark", "bikes", "boat", "graf", "leuven", "wall"};
  return sets;
}

std::string oxford_image_path(const std::string& oxford_dir, const std::string& set, int index) {
  return oxford_dir + "/" + set + "/img" + std::to_string(index) + (set == "boat" ? ".pgm" : ".ppm");
}

cv::Matx33d read_oxford_homography(const std::string& oxford_dir, const std::string& set, int index) {
  const std::string path = oxford_dir + "/" + set + "/H1to" + std::to_string(index) + "p";
  std::ifstream in(path);
  if (!in) throw FileError(path, "", "cannot be opened");
  cv::Matx33d h;
  for (int i = 0; i < 9; ++i)
    if (!(in >> h.val[i])) throw FileError(path, "", "expected nine numbers (a 3x3 homography)");
  return h;
}

std::vector<ReferenceRow> read_reference_table(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "", "cannot be opened");
  const auto& sets = oxford_sets();
  std::vector<ReferenceRow> rows;
  std::string line;
  while (std::getline(in, line)) {
    // | set | 1-N | kp1 | kpN | repeat% | matches | correct | precision% |
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, '|')) {
      const auto b = cell.find_first_not_of(' '), e = cell.find_last_not_of(' ');
      cells.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
    }
    if (cells.size() < 9 || std::find(sets.begin(), sets.end(), cells[1]) == sets.end()) continue;
    ReferenceRow row;
    row.set = cells[1];
    char dash = 0;
    int first = 0;
    std::istringstream pair(cells[2]);
    std::istringstream numbers(cells[3] + " " + cells[4] + " " + cells[5] + " " + cells[6] + " " + cells[7] + " " +
                               cells[8]);
    PairScore& s = row.score;
    if (!(pair >> first >> dash >> row.image) || first != 1 || dash != '-' ||
        !(numbers >> s.keypoints1 >> s.keypoints2 >> s.repeatability_percent >> s.matches >> s.correct >>
          s.precision_percent))
      throw FileError(path, row.set, "unreadable table row: " + line);
    rows.push_back(row);
  }
  if (rows.empty()) throw FileError(path, "", "no reference table rows found");
  return rows;
}

BarVerdict check_bar(const PairScore& ours, const PairScore& reference, const QualityBar& bar) {
  BarVerdict verdict;
  verdict.applies = reference.correct >= bar.min_reference_correct;
  if (!verdict.applies) return verdict;
  verdict.enough_correct = ours.correct >= bar.correct_fraction * reference.correct;
  verdict.precise_enough = ours.precision_percent >= reference.precision_percent - bar.precision_slack_points;
  return verdict;
}

}  // namespace gridlight
