// Bad and odd input: no crash, clear errors where refused, no keypoints where there are none.

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "gridlight/core/error.hpp"
#include "gridlight/features/surf.hpp"
#include "test_images.hpp"

namespace gridlight {
namespace {

std::size_t count(const cv::Mat& image, double threshold = 100) {
  SurfOptions o;
  o.hessian_threshold = threshold;
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  Surf::create(o)->detectAndCompute(image, cv::noArray(), keypoints, descriptors);
  EXPECT_EQ(descriptors.rows, static_cast<int>(keypoints.size()));
  return keypoints.size();
}

TEST(SurfInput, EmptyImageGivesNothing) {
  std::vector<cv::KeyPoint> keypoints(3);
  cv::Mat descriptors(3, 64, CV_32F);
  Surf::create()->detectAndCompute(cv::Mat(), cv::noArray(), keypoints, descriptors);
  EXPECT_TRUE(keypoints.empty());
  EXPECT_TRUE(descriptors.empty());
}

TEST(SurfInput, TinyImagesGiveNoKeypoints) {
  EXPECT_EQ(count(cv::Mat(1, 1, CV_8UC1, cv::Scalar(7)), 0), 0u);
  cv::Mat noise8(8, 8, CV_8UC1);
  cv::randu(noise8, 0, 256);
  EXPECT_EQ(count(noise8, 0), 0u);
  cv::Mat noise30(30, 30, CV_8UC1);
  cv::randu(noise30, 0, 256);
  EXPECT_NO_THROW(count(noise30, 0));
  cv::Mat strip(1, 500, CV_8UC1);
  cv::randu(strip, 0, 256);
  EXPECT_EQ(count(strip, 0), 0u);
}

TEST(SurfInput, ConstantImageGivesNoKeypoints) {
  EXPECT_EQ(count(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)), 0), 0u);
  EXPECT_EQ(count(cv::Mat(480, 640, CV_8UC1, cv::Scalar(255)), 0), 0u);
}

TEST(SurfInput, HugeThresholdGivesNoKeypoints) { EXPECT_EQ(count(test::graf_640(), 1e12), 0u); }

TEST(SurfInput, ZeroThresholdOnNoiseDoesNotCrash) {
  cv::Mat noise(240, 320, CV_8UC1);
  cv::RNG rng(4);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  EXPECT_GT(count(noise, 0), 100u);
}

TEST(SurfInput, ColourImagesAreConvertedToGrey) {
  const cv::Mat& grey = test::graf_640();
  cv::Mat bgr, bgra, grey_of_bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  cv::cvtColor(grey, bgra, cv::COLOR_GRAY2BGRA);
  const std::size_t n = count(grey, 400);
  EXPECT_GT(n, 0u);
  EXPECT_EQ(count(bgr, 400), n);
  EXPECT_EQ(count(bgra, 400), n);
}

void expect_refused(const cv::Mat& image, const std::string& words) {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  try {
    Surf::create()->detectAndCompute(image, cv::noArray(), keypoints, descriptors);
    ADD_FAILURE() << "accepted " << cv::typeToString(image.type());
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST(SurfInput, OtherDepthsAndChannelCountsAreRefusedClearly) {
  expect_refused(cv::Mat(64, 64, CV_16UC1, cv::Scalar(1000)), "8-bit");
  expect_refused(cv::Mat(64, 64, CV_32FC1, cv::Scalar(0.5)), "8-bit");
  expect_refused(cv::Mat(64, 64, CV_8UC2, cv::Scalar(1, 2)), "channels");
}

TEST(SurfInput, BadMaskIsRefused) {
  std::vector<cv::KeyPoint> keypoints;
  EXPECT_THROW(Surf::create()->detect(test::graf_640(), keypoints, cv::Mat(10, 10, CV_8UC1, cv::Scalar(1))),
               InvalidArgument);
}

TEST(SurfInput, ProvidedKeypointsAnywhereAreDescribedOrRefused) {
  const cv::Mat& image = test::graf_640();
  cv::Ptr<Surf> surf = Surf::create();
  // Off the image, at the corner, huge: described (finite, unit or zero length), no crash.
  std::vector<cv::KeyPoint> keypoints = {cv::KeyPoint(-50.f, -50.f, 20.f), cv::KeyPoint(0.f, 0.f, 20.f),
                                         cv::KeyPoint(320.f, 240.f, 2000.f), cv::KeyPoint(639.f, 479.f, 9.f)};
  cv::Mat descriptors;
  surf->compute(image, keypoints, descriptors);
  ASSERT_EQ(descriptors.rows, 4);
  for (int i = 0; i < 4; ++i) {
    const double n = cv::norm(descriptors.row(i));
    EXPECT_TRUE(std::abs(n - 1.0) < 1e-4 || n == 0.0) << i;
  }
  EXPECT_EQ(cv::norm(descriptors.row(0)), 0.0);  // nothing of the image under it
  std::vector<cv::KeyPoint> bad = {cv::KeyPoint(10.f, 10.f, std::nanf(""))};
  EXPECT_THROW(surf->compute(image, bad, descriptors), InvalidArgument);
  bad = {cv::KeyPoint(10.f, 10.f, -3.f)};
  EXPECT_THROW(surf->compute(image, bad, descriptors), InvalidArgument);
}

}  // namespace
}  // namespace gridlight
