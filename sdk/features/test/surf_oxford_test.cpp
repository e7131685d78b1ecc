// The quality bar of issue 4 on the Oxford affine data set: on every pair where the original SURF
// (figures parsed from oxford/REFERENCE.md at run time) finds >= 50 correct matches, gridlight::Surf
// finds >= 95% as many, with precision at most 2 points lower.

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <map>

#include "gridlight/features/evaluation.hpp"
#include "gridlight/features/surf.hpp"
#include "test_images.hpp"

namespace gridlight {
namespace {

struct Features {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  cv::Size size;
};

Features detect(Surf& surf, const std::string& path) {
  Features f;
  const cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  EXPECT_FALSE(image.empty()) << path;
  f.size = image.size();
  surf.detectAndCompute(image, cv::noArray(), f.keypoints, f.descriptors);
  return f;
}

TEST(SurfOxford, MeetsTheOriginalSurfOnEveryPairThatCounts) {
  const std::string oxford = test::data_path("oxford");
  const std::vector<ReferenceRow> rows = read_reference_table(oxford + "/REFERENCE.md");
  ASSERT_EQ(rows.size(), 30u);
  SurfOptions options;  // the reference's settings
  options.hessian_threshold = 400;
  cv::Ptr<Surf> surf = Surf::create(options);
  std::map<std::string, Features> first;
  int applies = 0;
  for (const ReferenceRow& row : rows) {
    if (!first.count(row.set)) first[row.set] = detect(*surf, oxford_image_path(oxford, row.set, 1));
    const Features& a = first[row.set];
    const Features b = detect(*surf, oxford_image_path(oxford, row.set, row.image));
    const PairScore ours = evaluate_pair(a.keypoints, a.descriptors, a.size, b.keypoints, b.descriptors, b.size,
                                         read_oxford_homography(oxford, row.set, row.image), cv::NORM_L2);
    const BarVerdict verdict = check_bar(ours, row.score);
    if (!verdict.applies) continue;
    ++applies;
    EXPECT_TRUE(verdict.enough_correct) << row.set << " 1-" << row.image << ": " << ours.correct
                                        << " correct, reference " << row.score.correct;
    EXPECT_TRUE(verdict.precise_enough) << row.set << " 1-" << row.image << ": precision " << ours.precision_percent
                                        << "%, reference " << row.score.precision_percent << "%";
  }
  EXPECT_EQ(applies, 24);  // the pairs where the reference has >= 50 correct matches
}

}  // namespace
}  // namespace gridlight
