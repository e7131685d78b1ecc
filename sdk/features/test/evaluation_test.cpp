// The Oxford protocol helpers on cases whose answer is known by construction.

#include <gtest/gtest.h>

#include "gridlight/core/error.hpp"
#include "gridlight/features/evaluation.hpp"
#include "test_images.hpp"

namespace gridlight {
namespace {

std::vector<cv::KeyPoint> grid(float size, cv::Point2f shift = {0, 0}) {
  std::vector<cv::KeyPoint> out;
  for (int y = 20; y < 200; y += 20)
    for (int x = 20; x < 300; x += 20) out.emplace_back(x + shift.x, y + shift.y, size);
  return out;
}

TEST(Evaluation, RepeatabilityCountsPositionAndSize) {
  const cv::Size size(320, 220);
  const cv::Matx33d identity = cv::Matx33d::eye();
  EXPECT_DOUBLE_EQ(repeatability_percent(grid(10), size, grid(10), size, identity), 100.0);
  EXPECT_DOUBLE_EQ(repeatability_percent(grid(10), size, grid(10, {2.f, 1.f}), size, identity), 100.0);
  EXPECT_DOUBLE_EQ(repeatability_percent(grid(10), size, grid(10, {3.f, 0.f}), size, identity), 0.0);
  EXPECT_DOUBLE_EQ(repeatability_percent(grid(10), size, grid(14), size, identity), 100.0);
  EXPECT_DOUBLE_EQ(repeatability_percent(grid(10), size, grid(16), size, identity), 0.0);
}

TEST(Evaluation, RepeatabilityScalesSizesByTheHomography) {
  // Image 2 is image 1 scaled by 2: positions and sizes double.
  const cv::Matx33d h(2, 0, 0, 0, 2, 0, 0, 0, 1);
  std::vector<cv::KeyPoint> doubled;
  for (auto kp : grid(10)) doubled.emplace_back(kp.pt * 2.f, 20.f);
  EXPECT_DOUBLE_EQ(repeatability_percent(grid(10), {320, 220}, doubled, {640, 440}, h), 100.0);
  for (auto& kp : doubled) kp.size = 10.f;
  EXPECT_DOUBLE_EQ(repeatability_percent(grid(10), {320, 220}, doubled, {640, 440}, h), 0.0);
}

TEST(Evaluation, OnlyVisibleKeypointsCount) {
  // Shift right by 160 px: half of image 1 leaves image 2; the visible half repeats perfectly.
  const cv::Matx33d h(1, 0, 160, 0, 1, 0, 0, 0, 1);
  std::vector<cv::KeyPoint> shifted;
  for (auto kp : grid(10))
    if (kp.pt.x + 160 < 320) shifted.emplace_back(kp.pt.x + 160, kp.pt.y, 10.f);
  EXPECT_DOUBLE_EQ(repeatability_percent(grid(10), {320, 220}, shifted, {320, 220}, h), 100.0);
}

TEST(Evaluation, MatchesAreRatioTestedAndCheckedAgainstH) {
  const cv::Size size(320, 220);
  const auto keypoints = grid(10);
  const int n = static_cast<int>(keypoints.size());
  cv::Mat d1(n, 8, CV_32F), d2;
  cv::RNG rng(1);
  rng.fill(d1, cv::RNG::UNIFORM, 0.f, 1.f);
  d2 = d1.clone();
  const PairScore same = evaluate_pair(keypoints, d1, size, keypoints, d2, size, cv::Matx33d::eye(), cv::NORM_L2);
  EXPECT_EQ(same.matches, n);
  EXPECT_EQ(same.correct, n);
  EXPECT_DOUBLE_EQ(same.precision_percent, 100.0);
  // Same descriptors, wrong geometry: all matches, none correct.
  const PairScore wrong = evaluate_pair(keypoints, d1, size, keypoints, d2, size,
                                        cv::Matx33d(1, 0, 10, 0, 1, 0, 0, 0, 1), cv::NORM_L2);
  EXPECT_EQ(wrong.matches, n);
  EXPECT_EQ(wrong.correct, 0);
  // Two identical candidates: the ratio test rejects every match.
  cv::Mat twice;
  cv::vconcat(d1, d1, twice);
  auto both = keypoints;
  both.insert(both.end(), keypoints.begin(), keypoints.end());
  EXPECT_EQ(evaluate_pair(keypoints, d1, size, both, twice, size, cv::Matx33d::eye(), cv::NORM_L2).matches, 0);
}

TEST(Evaluation, ReadsTheReferenceTableAndHomographies) {
  const std::string oxford = test::data_path("oxford");
  const auto rows = read_reference_table(oxford + "/REFERENCE.md");
  ASSERT_EQ(rows.size(), 30u);
  EXPECT_EQ(rows.front().set, "bark");
  EXPECT_EQ(rows.front().image, 2);
  EXPECT_GT(rows.front().score.keypoints1, 0);
  EXPECT_GT(rows.front().score.precision_percent, 0.0);
  for (const std::string& set : oxford_sets())
    for (int n = 2; n <= 6; ++n) EXPECT_NE(read_oxford_homography(oxford, set, n)(2, 2), 0.0) << set << n;
  EXPECT_THROW(read_reference_table(oxford + "/no-such-file.md"), FileError);
  EXPECT_THROW(read_oxford_homography(oxford, "no-such-set", 2), FileError);
}

TEST(Evaluation, BarAppliesFromFiftyCorrectMatches) {
  PairScore reference;
  reference.correct = 100;
  reference.precision_percent = 90;
  PairScore ours = reference;
  EXPECT_TRUE(check_bar(ours, reference).applies);
  EXPECT_TRUE(check_bar(ours, reference).holds());
  ours.correct = 94;
  EXPECT_FALSE(check_bar(ours, reference).holds());
  ours.correct = 95;
  ours.precision_percent = 87.9;
  EXPECT_FALSE(check_bar(ours, reference).holds());
  ours.precision_percent = 88.0;
  EXPECT_TRUE(check_bar(ours, reference).holds());
  reference.correct = 49;
  ours.correct = 0;
  EXPECT_FALSE(check_bar(ours, reference).applies);
  EXPECT_TRUE(check_bar(ours, reference).holds());
}

}  // namespace
}  // namespace gridlight
