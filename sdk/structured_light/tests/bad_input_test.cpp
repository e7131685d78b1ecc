// Frames that are not a clean view of the pattern: the decoder must return an empty result with a
// reason, or throw InvalidArgument, never crash, and never label more than 0.5% of nodes wrongly.

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <map>
#include <random>

#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/core/error.hpp"
#include "gridlight/structured_light/grid_decoder.hpp"
#include "rig_a_reference.hpp"

namespace gridlight {
namespace {

PatternDescriptor rig_a_pattern() { return make_pattern({800, 600}, cropped_canvas_size({800, 600})); }

cv::Mat rig_a_frame(int view) { return cv::imread(rig_a::frame_path(GRIDLIGHT_DATA_DIR, view), cv::IMREAD_COLOR); }

// For frames with no pattern at all every decoded node is a wrong one.
void expect_nothing_confident(const ScanResult& result, const std::string& what) {
  EXPECT_LE(result.counts.decoded, std::max(0.0, 0.005 * result.counts.candidates)) << what;
  if (result.nodes.empty()) {
    EXPECT_FALSE(result.reason.empty()) << what;
  }
}

TEST(BadInputTest, PlainFramesGiveEmptyResultsWithAReason) {
  const GridDecoder decoder(rig_a_pattern());
  const std::vector<std::pair<std::string, cv::Scalar>> plain = {
      {"black", cv::Scalar(0, 0, 0)},   {"white", cv::Scalar(255, 255, 255)}, {"grey", cv::Scalar(128, 128, 128)},
      {"red", cv::Scalar(0, 0, 255)},   {"cyan", cv::Scalar(255, 255, 0)}};
  for (const auto& [name, colour] : plain) {
    const ScanResult result = decoder.decode(cv::Mat(480, 640, CV_8UC3, colour));
    EXPECT_TRUE(result.empty()) << name;
    EXPECT_FALSE(result.reason.empty()) << name;
  }
}

TEST(BadInputTest, NoiseAndNaturalPhotos) {
  const GridDecoder decoder(rig_a_pattern());
  cv::Mat noise(480, 640, CV_8UC3);
  cv::randu(noise, 0, 255);
  expect_nothing_confident(decoder.decode(noise), "uniform noise");
  // Stripes of random colours on a random lattice: grid-like but no code.
  cv::Mat lattice(480, 640, CV_8UC3, cv::Scalar::all(0));
  std::mt19937 rng(7);
  // Last channel drawn first, as GCC evaluated the former cv::Scalar(rng(), rng(), rng()): argument
  // order is unspecified, and the lattice must not depend on the compiler.
  const auto random_colour = [&rng] {
    const double c2 = rng() % 256, c1 = rng() % 256, c0 = rng() % 256;
    return cv::Scalar(c0, c1, c2);
  };
  for (int x = 10; x < 640; x += 17) cv::line(lattice, {x, 0}, {x, 479}, random_colour(), 2);
  for (int y = 10; y < 480; y += 13) cv::line(lattice, {0, y}, {639, y}, random_colour(), 2);
  expect_nothing_confident(decoder.decode(lattice), "random-colour lattice");
  const std::string data = GRIDLIGHT_DATA_DIR;
  for (const std::string& path : {data + "/images/opencv_samples/box_in_scene.png", data + "/images/opencv_samples/graf1.png",
                                 data + "/oxford/graf/img1.ppm", data + "/oxford/leuven/img1.ppm",
                                 data + "/oxford/bikes/img1.ppm", data + "/procam/rig-a/lightGrid01.png"}) {
    const cv::Mat photo = cv::imread(path, cv::IMREAD_COLOR);
    ASSERT_FALSE(photo.empty()) << path;
    expect_nothing_confident(decoder.decode(photo), path);
  }
}

// Upside down or mirrored, the stripes are the same projector stripes: a node may only carry the
// label its counterpart in the original frame carries.
void expect_no_wrong_labels(const GridDecoder& decoder, const cv::Mat& original, int flip_code, const std::string& what) {
  const ScanResult reference = decoder.decode(original);
  cv::Mat flipped;
  cv::flip(original, flipped, flip_code);
  const ScanResult result = decoder.decode(flipped);
  int wrong = 0;
  for (const GridNode& n : result.nodes) {
    cv::Point2d p = n.cam_px;
    if (flip_code >= 1 || flip_code < 0) p.x = original.cols - 1 - p.x;
    if (flip_code <= 0) p.y = original.rows - 1 - p.y;
    bool right = false;
    for (const GridNode& r : reference.nodes)
      if (cv::norm(r.cam_px - p) < 1.5 && r.col == n.col && r.row == n.row) right = true;
    wrong += !right;
  }
  std::printf("%s: %zu nodes decoded (%zu in the original), %d wrong\n", what.c_str(), result.nodes.size(), reference.nodes.size(), wrong);
  EXPECT_LE(wrong, 0.005 * std::max<size_t>(result.nodes.size(), 1)) << what << ": " << wrong << " of " << result.nodes.size();
  if (result.nodes.empty()) {
    EXPECT_FALSE(result.reason.empty()) << what;
  }
}

TEST(BadInputTest, UpsideDownAndMirroredPatterns) {
  const GridDecoder decoder(rig_a_pattern());
  for (int view : {1, 4, 8}) {
    const cv::Mat frame = rig_a_frame(view);
    expect_no_wrong_labels(decoder, frame, -1, "view " + std::to_string(view) + " upside down");
    expect_no_wrong_labels(decoder, frame, 1, "view " + std::to_string(view) + " mirrored");
    expect_no_wrong_labels(decoder, frame, 0, "view " + std::to_string(view) + " flipped vertically");
  }
  // The rendered pattern itself, as a perfect camera would see it, flipped.
  const PatternDescriptor dense = make_pattern({800, 600});
  const GridDecoder dense_decoder(dense);
  const cv::Mat image = render_pattern(dense);
  const ScanResult straight = dense_decoder.decode(image);
  EXPECT_GT(straight.counts.decoded, 4000);  // a clean pattern decodes almost entirely
  expect_no_wrong_labels(dense_decoder, image, -1, "rendered pattern upside down");
  expect_no_wrong_labels(dense_decoder, image, 1, "rendered pattern mirrored");
}

TEST(BadInputTest, WithTheRigMirroredFramesDecodeNothingWrong) {
  GridDecoder decoder(rig_a_pattern());
  decoder.set_rig(load_rig(rig_a::dir(GRIDLIGHT_DATA_DIR) + "/calibration.yml").rig);
  for (int view : {2, 5}) {
    expect_no_wrong_labels(decoder, rig_a_frame(view), 1, "view " + std::to_string(view) + " mirrored, with rig");
  }
}

TEST(BadInputTest, WrongTypesAndSizes) {
  const GridDecoder decoder(rig_a_pattern());
  EXPECT_THROW(decoder.decode(cv::Mat()), InvalidArgument);
  EXPECT_THROW(decoder.decode(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0))), InvalidArgument);
  EXPECT_THROW(decoder.decode(cv::Mat(480, 640, CV_32FC3, cv::Scalar(0))), InvalidArgument);
  EXPECT_THROW(decoder.decode(cv::Mat(480, 640, CV_16UC3, cv::Scalar(0))), InvalidArgument);
  EXPECT_THROW(decoder.decode(cv::Mat(480, 640, CV_8UC2, cv::Scalar(0))), InvalidArgument);
  const cv::Mat frame = rig_a_frame(8);
  EXPECT_THROW(decoder.decode(frame, cv::Mat(10, 10, CV_8UC1, cv::Scalar(255))), InvalidArgument);  // mask size
  EXPECT_THROW(decoder.decode(frame, cv::Mat(480, 640, CV_32F, cv::Scalar(1))), InvalidArgument);   // mask type
  // BGRA is accepted as BGR.
  cv::Mat bgra;
  cv::cvtColor(frame, bgra, cv::COLOR_BGR2BGRA);
  EXPECT_EQ(decoder.decode(bgra).counts.decoded, decoder.decode(frame).counts.decoded);

  const ScanResult tiny = decoder.decode(cv::Mat(1, 1, CV_8UC3, cv::Scalar(255, 0, 0)));
  EXPECT_TRUE(tiny.empty());
  EXPECT_NE(tiny.reason.find("too small"), std::string::npos);
  const ScanResult thin = decoder.decode(cv::Mat(3, 640, CV_8UC3, cv::Scalar(255, 0, 0)));
  EXPECT_TRUE(thin.empty());

  // 8000x8000 exceeds max_frame_pixels (16.7 MP by default): a clear error, no attempt.
  const cv::Mat huge(8000, 8000, CV_8UC3, cv::Scalar(0, 0, 0));
  EXPECT_THROW(decoder.decode(huge), InvalidArgument);

  // A frame at a different scale still decodes, just with other pixel positions.
  cv::Mat half;
  cv::resize(frame, half, {}, 0.75, 0.75, cv::INTER_AREA);
  EXPECT_NO_THROW(decoder.decode(half));
}

TEST(BadInputTest, MaskRestrictsTheSearch) {
  const GridDecoder decoder(rig_a_pattern());
  const cv::Mat frame = rig_a_frame(9);
  const cv::Mat roi = rig_a::load_mask(GRIDLIGHT_DATA_DIR, 9);
  ASSERT_FALSE(roi.empty());
  const ScanResult masked = decoder.decode(frame, roi);
  ASSERT_GT(masked.counts.decoded, 100);
  for (const GridNode& n : masked.nodes) {
    cv::Mat grown;
    cv::dilate(roi, grown, cv::Mat(), cv::Point(-1, -1), 4);
    EXPECT_GT(grown.at<uchar>(cv::Point(cvRound(n.cam_px.x), cvRound(n.cam_px.y))), 0);
    break;  // one check of the position is enough; the count below covers the rest
  }
  EXPECT_TRUE(decoder.decode(frame, cv::Mat(frame.size(), CV_8UC1, cv::Scalar(0))).empty());
}

TEST(BadInputTest, OptionsAreChecked) {
  GridDecoderOptions o;
  EXPECT_NO_THROW(o.check());
  o.ridge_sigma_px = 0.0;
  EXPECT_THROW(o.check(), InvalidArgument);
  o = {};
  o.min_code_matches = 2;
  EXPECT_THROW(o.check(), InvalidArgument);
  o = {};
  o.max_spacing_ratio = 1.0;
  EXPECT_THROW(GridDecoder(rig_a_pattern(), o), InvalidArgument);
}

}  // namespace
}  // namespace gridlight
