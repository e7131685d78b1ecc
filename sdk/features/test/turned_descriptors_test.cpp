// turn_surf_descriptors against Surf itself. Upright SURF describes every keypoint at angle 0 of
// the image axes. In an image turned clockwise by exactly a quarter (cv::rotate, a pixel
// permutation) the same keypoints' axes at angle 0 are, on the original content, at -90 deg: their
// descriptors must be the original upright ones turned by -1 quarter, computed without the image.

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cmath>

#include "gridlight/core/error.hpp"
#include "gridlight/features/surf.hpp"
#include "test_images.hpp"

namespace gridlight {
namespace {

struct Detected {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

Detected detect(const cv::Mat& image, bool extended) {
  Detected d;
  Surf::create({.hessian_threshold = 400, .extended = extended, .upright = true})->detectAndCompute(image, cv::noArray(), d.keypoints,
                                                                                  d.descriptors);
  return d;
}

// Keypoints of the clockwise-turned image that are the original's (position mapped, same size):
// their upright descriptors against the original's turned by -1 quarter. Returns how many pairs
// were compared and how many of them agree to `tolerance` (L2), and how many would without the turn.
struct Agreement {
  int compared = 0, agree = 0, agree_unturned = 0;
};
Agreement compare_turned(const cv::Mat& image, bool extended, double tolerance) {
  cv::Mat turned_image;
  cv::rotate(image, turned_image, cv::ROTATE_90_CLOCKWISE);  // (x, y) -> (rows - 1 - y, x)
  const Detected a = detect(image, extended), b = detect(turned_image, extended);
  const cv::Mat predicted = turn_surf_descriptors(a.descriptors, -1);
  Agreement out;
  for (std::size_t i = 0; i < a.keypoints.size(); ++i) {
    const cv::KeyPoint& k = a.keypoints[i];
    const cv::Point2f at(static_cast<float>(image.rows - 1) - k.pt.y, k.pt.x);
    for (std::size_t j = 0; j < b.keypoints.size(); ++j) {
      const cv::KeyPoint& q = b.keypoints[j];
      if (cv::norm(q.pt - at) > 0.05 || std::abs(q.size - k.size) > 0.05) continue;
      ++out.compared;
      const cv::Mat got = b.descriptors.row(static_cast<int>(j));
      out.agree += cv::norm(predicted.row(static_cast<int>(i)), got, cv::NORM_L2) < tolerance;
      out.agree_unturned += cv::norm(a.descriptors.row(static_cast<int>(i)), got, cv::NORM_L2) < tolerance;
      break;
    }
  }
  return out;
}

TEST(TurnedDescriptors, AreTheDescriptorsOfTheTurnedImage) {
  const Agreement a = compare_turned(test::graf_640(), false, 1e-3);
  ASSERT_GT(a.compared, 300);
  EXPECT_GE(a.agree, 0.99 * a.compared) << a.agree << " of " << a.compared;
  EXPECT_LT(a.agree_unturned, 0.05 * a.compared);
}

TEST(TurnedDescriptors, ExtendedDescriptorsTurnToo) {
  // The extended sums split on the sign of a response: a response that is zero up to rounding
  // can land on either side, so a few rows differ by more.
  const Agreement a = compare_turned(test::graf_640(), true, 0.05);
  ASSERT_GT(a.compared, 300);
  EXPECT_GE(a.agree, 0.95 * a.compared) << a.agree << " of " << a.compared;
  EXPECT_LT(a.agree_unturned, 0.05 * a.compared);
}

TEST(TurnedDescriptors, FourQuarterTurnsAreNoTurnAndTurnsCompose) {
  const Detected a = detect(test::graf_640(), false);
  ASSERT_GT(a.descriptors.rows, 100);
  EXPECT_EQ(cv::norm(turn_surf_descriptors(a.descriptors, 4), a.descriptors, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(turn_surf_descriptors(a.descriptors, 0), a.descriptors, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(turn_surf_descriptors(turn_surf_descriptors(a.descriptors, 1), 2),
                     turn_surf_descriptors(a.descriptors, 3), cv::NORM_INF),
            0.0);
  EXPECT_EQ(cv::norm(turn_surf_descriptors(a.descriptors, -1), turn_surf_descriptors(a.descriptors, 3), cv::NORM_INF),
            0.0);
  // A turned row is another row: a quarter turn is not the identity on a real descriptor.
  EXPECT_GT(cv::norm(turn_surf_descriptors(a.descriptors, 1), a.descriptors, cv::NORM_INF), 0.1);
}

TEST(TurnedDescriptors, OtherDescriptorsAreRefused) {
  EXPECT_THROW(turn_surf_descriptors(cv::Mat::zeros(3, 32, CV_8U), 1), InvalidArgument);
  EXPECT_THROW(turn_surf_descriptors(cv::Mat::zeros(3, 60, CV_32F), 1), InvalidArgument);
  EXPECT_THROW(turn_surf_descriptors(cv::Mat::zeros(3, 64, CV_64F), 1), InvalidArgument);
  EXPECT_EQ(turn_surf_descriptors(cv::Mat(), 1).rows, 0);
}

}  // namespace
}  // namespace gridlight
