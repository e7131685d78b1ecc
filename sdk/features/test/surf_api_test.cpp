// gridlight::Surf as a cv::Feature2D: options, accessors, keypoint fields, determinism, cap, stats.

#include <gtest/gtest.h>
#include <opencv2/features2d.hpp>

#include <algorithm>
#include <cmath>
#include <set>

#include "gridlight/core/error.hpp"
#include "gridlight/features/surf.hpp"
#include "test_images.hpp"

namespace gridlight {
namespace {

SurfOptions at(double threshold) {
  SurfOptions o;
  o.hessian_threshold = threshold;
  return o;
}

struct Result {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

Result run(const cv::Mat& image, const SurfOptions& options) {
  Result r;
  Surf::create(options)->detectAndCompute(image, cv::noArray(), r.keypoints, r.descriptors);
  return r;
}

bool identical(const Result& a, const Result& b) {
  if (a.keypoints.size() != b.keypoints.size()) return false;
  for (std::size_t i = 0; i < a.keypoints.size(); ++i) {
    const cv::KeyPoint &p = a.keypoints[i], &q = b.keypoints[i];
    if (p.pt != q.pt || p.size != q.size || p.angle != q.angle || p.response != q.response || p.octave != q.octave ||
        p.class_id != q.class_id)
      return false;
  }
  return a.descriptors.size() == b.descriptors.size() &&
         (a.descriptors.empty() || cv::norm(a.descriptors, b.descriptors, cv::NORM_INF) == 0.0);
}

TEST(SurfOptions, DefaultsAreTheDocumentedOnes) {
  const SurfOptions o;
  EXPECT_EQ(o.hessian_threshold, 100.0);
  EXPECT_EQ(o.n_octaves, 4);
  EXPECT_EQ(o.n_octave_layers, 3);
  EXPECT_FALSE(o.extended);
  EXPECT_FALSE(o.upright);
  EXPECT_EQ(o.max_keypoints, 0);
  EXPECT_EQ(o.threads, 1);
  EXPECT_NO_THROW(o.check());
}

void expect_refused(SurfOptions o, const std::string& field) {
  try {
    o.check();
    ADD_FAILURE() << field << " accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
  EXPECT_THROW(Surf::create(o), InvalidArgument);
}

TEST(SurfOptions, CheckNamesTheBadField) {
  SurfOptions o;
  o.hessian_threshold = -1;
  expect_refused(o, "hessian_threshold");
  o = {};
  o.hessian_threshold = std::nan("");
  expect_refused(o, "hessian_threshold");
  o = {};
  o.n_octaves = 0;
  expect_refused(o, "n_octaves");
  o = {};
  o.n_octave_layers = 0;
  expect_refused(o, "n_octave_layers");
  o = {};
  o.max_keypoints = -5;
  expect_refused(o, "max_keypoints");
  o = {};
  o.threads = 0;
  expect_refused(o, "threads");
}

TEST(Surf, AccessorsMirrorXfeatures2dSurf) {
  cv::Ptr<Surf> surf = Surf::create();
  surf->setHessianThreshold(350);
  surf->setNOctaves(3);
  surf->setNOctaveLayers(2);
  surf->setExtended(true);
  surf->setUpright(true);
  EXPECT_EQ(surf->getHessianThreshold(), 350);
  EXPECT_EQ(surf->getNOctaves(), 3);
  EXPECT_EQ(surf->getNOctaveLayers(), 2);
  EXPECT_TRUE(surf->getExtended());
  EXPECT_TRUE(surf->getUpright());
  EXPECT_EQ(surf->descriptorSize(), 128);
  EXPECT_EQ(surf->descriptorType(), CV_32F);
  EXPECT_EQ(surf->defaultNorm(), cv::NORM_L2);
  EXPECT_THROW(surf->setNOctaves(0), InvalidArgument);
  EXPECT_EQ(surf->getNOctaves(), 3);  // a refused setter changes nothing
}

TEST(Surf, ParametersRoundTripThroughFileStorage) {
  cv::Ptr<Surf> surf = Surf::create(at(321));
  surf->setExtended(true);
  surf->setNOctaveLayers(4);
  cv::FileStorage out(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  surf->write(out);
  const std::string text = out.releaseAndGetString();
  cv::FileStorage in(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  cv::Ptr<Surf> copy = Surf::create();
  copy->read(in.root());
  EXPECT_EQ(copy->getHessianThreshold(), 321);
  EXPECT_TRUE(copy->getExtended());
  EXPECT_EQ(copy->getNOctaveLayers(), 4);
}

TEST(Surf, KeypointsAreFilledAsOpenCvUsersExpect) {
  const cv::Mat& image = test::graf_640();
  const Result r = run(image, at(400));
  ASSERT_GT(r.keypoints.size(), 1000u);
  ASSERT_EQ(r.descriptors.rows, static_cast<int>(r.keypoints.size()));
  ASSERT_EQ(r.descriptors.cols, 64);
  ASSERT_EQ(r.descriptors.type(), CV_32F);
  std::set<int> octaves, classes;
  for (int i = 0; i < static_cast<int>(r.keypoints.size()); ++i) {
    const cv::KeyPoint& kp = r.keypoints[i];
    EXPECT_GE(kp.pt.x, 0.f);
    EXPECT_GE(kp.pt.y, 0.f);
    EXPECT_LT(kp.pt.x, image.cols);
    EXPECT_LT(kp.pt.y, image.rows);
    EXPECT_GE(kp.size, 9.f);
    EXPECT_GE(kp.angle, 0.f);
    EXPECT_LT(kp.angle, 360.f);
    EXPECT_GT(kp.response, 400.f);
    octaves.insert(kp.octave);
    classes.insert(kp.class_id);
    EXPECT_NEAR(cv::norm(r.descriptors.row(i)), 1.0, 1e-4);
  }
  EXPECT_EQ(octaves, (std::set<int>{0, 1, 2, 3}));
  EXPECT_EQ(classes, (std::set<int>{-1, 1}));
}

TEST(Surf, DetectThenComputeEqualsDetectAndCompute) {
  const cv::Mat& image = test::graf_640();
  const Result joint = run(image, at(400));
  cv::Ptr<Surf> surf = Surf::create(at(400));
  Result split;
  surf->detect(image, split.keypoints);
  surf->compute(image, split.keypoints, split.descriptors);
  EXPECT_TRUE(identical(joint, split));
}

TEST(Surf, DescriptorOfAKeypointDoesNotDependOnTheOthers) {
  // Described alone (no shared box images get prepared) or with 2000 others: the same bits.
  const cv::Mat& image = test::graf_640();
  const Result all = run(image, at(400));
  ASSERT_GT(all.keypoints.size(), 500u);
  cv::Ptr<Surf> surf = Surf::create(at(400));
  for (std::size_t i : {std::size_t{0}, all.keypoints.size() / 2, all.keypoints.size() - 1}) {
    std::vector<cv::KeyPoint> one = {all.keypoints[i]};
    cv::Mat descriptor;
    surf->compute(image, one, descriptor);
    ASSERT_EQ(descriptor.rows, 1);
    EXPECT_EQ(cv::norm(descriptor, all.descriptors.row(static_cast<int>(i)), cv::NORM_INF), 0.0) << i;
  }
}

TEST(Surf, IsDeterministicForAnyThreadCount) {
  const cv::Mat& image = test::graf_640();
  SurfOptions options = at(300);
  const Result first = run(image, options);
  const Result again = run(image, options);
  options.threads = 3;
  const Result threaded = run(image, options);
  EXPECT_TRUE(identical(first, again));
  EXPECT_TRUE(identical(first, threaded));
}

TEST(Surf, ExtendedAndUprightModes) {
  const cv::Mat& image = test::graf_640();
  SurfOptions options = at(400);
  options.extended = true;
  options.upright = true;
  const Result r = run(image, options);
  ASSERT_FALSE(r.keypoints.empty());
  EXPECT_EQ(r.descriptors.cols, 128);
  for (int i = 0; i < r.descriptors.rows; ++i) {
    EXPECT_EQ(r.keypoints[i].angle, 0.f);
    EXPECT_NEAR(cv::norm(r.descriptors.row(i)), 1.0, 1e-4);
  }
}

TEST(Surf, CapKeepsTheStrongestSpreadOverTheImage) {
  const cv::Mat& image = test::graf_640();
  const Result all = run(image, at(100));
  SurfOptions options = at(100);
  options.max_keypoints = 400;
  const Result capped = run(image, options);
  ASSERT_GT(all.keypoints.size(), 1000u);
  ASSERT_EQ(capped.keypoints.size(), 400u);
  ASSERT_EQ(capped.descriptors.rows, 400);
  // The single strongest keypoint survives.
  const auto strongest = *std::max_element(all.keypoints.begin(), all.keypoints.end(),
                                           [](const auto& a, const auto& b) { return a.response < b.response; });
  EXPECT_TRUE(std::any_of(capped.keypoints.begin(), capped.keypoints.end(),
                          [&](const cv::KeyPoint& kp) { return kp.pt == strongest.pt && kp.size == strongest.size; }));
  // Every quarter of the image that has keypoints keeps some: the cap does not only take the
  // strongest texture.
  int quarters[4] = {0, 0, 0, 0}, quarters_all[4] = {0, 0, 0, 0};
  auto quarter = [&](const cv::KeyPoint& kp) { return (kp.pt.x >= image.cols / 2) + 2 * (kp.pt.y >= image.rows / 2); };
  for (const auto& kp : all.keypoints) ++quarters_all[quarter(kp)];
  for (const auto& kp : capped.keypoints) ++quarters[quarter(kp)];
  for (int q = 0; q < 4; ++q)
    if (quarters_all[q] > 100) {
      EXPECT_GE(quarters[q], 40) << "quarter " << q;
    }
  // Under the cap nothing changes.
  options.max_keypoints = static_cast<int>(all.keypoints.size()) + 10;
  EXPECT_TRUE(identical(all, run(image, options)));
}

TEST(Surf, MaskKeepsOnlyKeypointsOnIt) {
  const cv::Mat& image = test::graf_640();
  cv::Mat mask = cv::Mat::zeros(image.size(), CV_8UC1);
  mask(cv::Rect(0, 0, image.cols / 2, image.rows)).setTo(255);
  std::vector<cv::KeyPoint> keypoints;
  Surf::create(at(400))->detect(image, keypoints, mask);
  ASSERT_GT(keypoints.size(), 100u);
  for (const auto& kp : keypoints) EXPECT_LT(kp.pt.x, image.cols / 2 + 0.5f);
}

TEST(Surf, StatsReportStagesAndCounts) {
  cv::Ptr<Surf> surf = Surf::create(at(400));
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  surf->detectAndCompute(test::graf_640(), cv::noArray(), keypoints, descriptors);
  const SurfStats& stats = surf->last_stats();
  EXPECT_EQ(stats.keypoints, keypoints.size());
  EXPECT_GE(stats.detected, keypoints.size());
  for (const char* stage : {"integral", "detect", "orientation", "describe"}) {
    const auto& stages = stats.timings.stages;
    EXPECT_TRUE(std::any_of(stages.begin(), stages.end(), [&](const StageTiming& s) { return s.stage == stage; }))
        << stage;
  }
}

TEST(Surf, HigherThresholdGivesFewerKeypoints) {
  const cv::Mat& image = test::graf_640();
  const std::size_t low = run(image, at(200)).keypoints.size();
  const std::size_t mid = run(image, at(400)).keypoints.size();
  const std::size_t high = run(image, at(1600)).keypoints.size();
  EXPECT_GT(low, mid);
  EXPECT_GT(mid, high);
  // The threshold means what it means in xfeatures2d::SURF: about 2000 keypoints here at 400.
  EXPECT_GT(mid, 1500u);
  EXPECT_LT(mid, 2600u);
}

}  // namespace
}  // namespace gridlight
