// Invariance of gridlight::Surf under synthetic transforms of real photos: rotation, scale,
// brightness and noise. Each transform has a known homography, so the Oxford protocol of
// evaluation.hpp measures repeatability and the share of correct 2-NN matches. The thresholds were
// set from measured values (docs/features.md) with a margin, so a real regression trips them.

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "gridlight/features/evaluation.hpp"
#include "gridlight/features/surf.hpp"
#include "test_images.hpp"

namespace gridlight {
namespace {

struct Transformed {
  cv::Mat image;
  cv::Matx33d h;  // source pixels -> transformed pixels
};

// Rotates by `degrees` and scales by `scale` about the centre, onto a canvas that holds it all.
Transformed rotate_scale(const cv::Mat& src, double degrees, double scale) {
  const cv::Point2f centre(0.5f * (src.cols - 1), 0.5f * (src.rows - 1));
  cv::Mat a = cv::getRotationMatrix2D(centre, degrees, scale);
  const cv::Rect2f bounds = cv::RotatedRect(centre, cv::Size2f(src.size()) * static_cast<float>(scale),
                                            static_cast<float>(degrees))
                                .boundingRect2f();
  a.at<double>(0, 2) += 0.5 * (bounds.width - 1) - centre.x;
  a.at<double>(1, 2) += 0.5 * (bounds.height - 1) - centre.y;
  Transformed t;
  cv::warpAffine(src, t.image, a, cv::Size(cvCeil(bounds.width), cvCeil(bounds.height)), cv::INTER_LINEAR,
                 cv::BORDER_CONSTANT, cv::Scalar(0));
  t.h = cv::Matx33d(a.at<double>(0, 0), a.at<double>(0, 1), a.at<double>(0, 2), a.at<double>(1, 0),
                    a.at<double>(1, 1), a.at<double>(1, 2), 0, 0, 1);
  return t;
}

struct Features {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  cv::Size size;
};

Features detect(const cv::Mat& image, const SurfOptions& options) {
  Features f;
  f.size = image.size();
  Surf::create(options)->detectAndCompute(image, cv::noArray(), f.keypoints, f.descriptors);
  return f;
}

PairScore score(const Features& a, const Features& b, const cv::Matx33d& h) {
  return evaluate_pair(a.keypoints, a.descriptors, a.size, b.keypoints, b.descriptors, b.size, h, cv::NORM_L2);
}

// Correct matches per keypoint of the reference image: what a tracker gets out of a frame.
double match_rate(const PairScore& s) { return s.keypoints1 ? 100.0 * s.correct / s.keypoints1 : 0.0; }

SurfOptions options_at(double threshold, bool upright = false) {
  SurfOptions o;
  o.hessian_threshold = threshold;
  o.upright = upright;
  return o;
}

class Invariance : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { reference_ = new Features(detect(test::graf_640(), options_at(400))); }
  static void TearDownTestSuite() {
    delete reference_;
    reference_ = nullptr;
  }
  static Features* reference_;
};
Features* Invariance::reference_ = nullptr;

TEST_F(Invariance, RotationsInFifteenDegreeSteps) {
  for (int degrees = 0; degrees <= 360; degrees += 15) {
    const Transformed t = rotate_scale(test::graf_640(), degrees, 1.0);
    const PairScore s = score(*reference_, detect(t.image, options_at(400)), t.h);
    // Right angles resample nothing and the box filters turn into themselves; other angles blur
    // every pixel and box filters respond least like the rotated ones at odd multiples of 45
    // degrees (measured: right angles 100% everywhere; otherwise repeatability 49.5-66%, match
    // rate 24-43.5%, precision 85.4-92.5%).
    const bool right_angle = degrees % 90 == 0;
    EXPECT_GE(s.repeatability_percent, right_angle ? 98.0 : 45.0) << degrees << " degrees";
    EXPECT_GE(match_rate(s), right_angle ? 98.0 : 20.0) << degrees << " degrees";
    EXPECT_GE(s.precision_percent, right_angle ? 98.0 : 82.0) << degrees << " degrees";
  }
}

TEST_F(Invariance, ScalesFromHalfToDouble) {
  for (double scale : {0.5, 0.7, 1.4, 2.0}) {
    const Transformed t = rotate_scale(test::graf_640(), 0.0, scale);
    const PairScore s = score(*reference_, detect(t.image, options_at(400)), t.h);
    // Measured: repeatability 72.6-95.9%, match rate 39-80.6%, precision 92.2-98.1%.
    EXPECT_GE(s.repeatability_percent, 65.0) << "scale " << scale;
    EXPECT_GE(match_rate(s), 32.0) << "scale " << scale;
    EXPECT_GE(s.precision_percent, 88.0) << "scale " << scale;
  }
}

TEST_F(Invariance, BrightnessPlusMinusThirtyPercent) {
  for (double gain : {0.7, 1.3}) {
    cv::Mat changed;
    test::graf_640().convertTo(changed, CV_8U, gain);
    const PairScore s = score(*reference_, detect(changed, options_at(400)), cv::Matx33d::eye());
    // Fewer keypoints pass the fixed threshold on a darker image, but those found repeat.
    // Measured: repeatability 92.6-99.2%, match rate 74.8-84.3%, precision 98.3-98.9%.
    EXPECT_GE(s.repeatability_percent, 88.0) << "gain " << gain;
    EXPECT_GE(match_rate(s), 65.0) << "gain " << gain;
    EXPECT_GE(s.precision_percent, 95.0) << "gain " << gain;
  }
}

TEST_F(Invariance, GaussianNoiseSigmaFive) {
  cv::Mat noise(test::graf_640().size(), CV_16SC1), noisy;
  cv::RNG rng(2008);
  rng.fill(noise, cv::RNG::NORMAL, 0, 5);
  cv::Mat wide;
  test::graf_640().convertTo(wide, CV_16SC1);
  cv::Mat(wide + noise).convertTo(noisy, CV_8U);
  const PairScore s = score(*reference_, detect(noisy, options_at(400)), cv::Matx33d::eye());
  // Measured: repeatability 91.1%, match rate 86%, precision 98.7%.
  EXPECT_GE(s.repeatability_percent, 85.0);
  EXPECT_GE(match_rate(s), 75.0);
  EXPECT_GE(s.precision_percent, 95.0);
}

TEST_F(Invariance, BoxPhotoRotated) {
  // A second, smaller real photo, with a lower threshold for enough keypoints.
  const Features box = detect(test::box(), options_at(200));
  ASSERT_GT(box.keypoints.size(), 100u);
  for (int degrees : {30, 105, 200, 285}) {
    const Transformed t = rotate_scale(test::box(), degrees, 1.0);
    const PairScore s = score(box, detect(t.image, options_at(200)), t.h);
    // Measured: repeatability 51.8-61.9%, match rate 20.4-29.2%, precision 91.2-96.4%.
    EXPECT_GE(s.repeatability_percent, 45.0) << degrees << " degrees";
    EXPECT_GE(match_rate(s), 15.0) << degrees << " degrees";
    EXPECT_GE(s.precision_percent, 85.0) << degrees << " degrees";
  }
}

TEST_F(Invariance, UprightModeIsRotationSensitive) {
  const Features upright = detect(test::graf_640(), options_at(400, true));
  const Transformed small = rotate_scale(test::graf_640(), 5, 1.0);
  const Transformed large = rotate_scale(test::graf_640(), 60, 1.0);
  const PairScore small_upright = score(upright, detect(small.image, options_at(400, true)), small.h);
  const PairScore large_upright = score(upright, detect(large.image, options_at(400, true)), large.h);
  const PairScore large_oriented = score(*reference_, detect(large.image, options_at(400)), large.h);
  // U-SURF copes with a small roll (measured match rate 59.9%) ...
  EXPECT_GE(match_rate(small_upright), 50.0);
  // ... but not with a large one (measured 0%), where oriented SURF does (26.7%).
  EXPECT_LT(match_rate(large_upright), 5.0);
  EXPECT_GT(match_rate(large_oriented), 6.0 * std::max(1.0, match_rate(large_upright)));
}

}  // namespace
}  // namespace gridlight
