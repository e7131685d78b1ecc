// The decoder and the reconstruction against the real rig-a captures (shared/data/procam) and the
// bars of issue 3: reference nodes found, their labels, epipolar agreement, planarity.

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <map>

#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/structured_light/scanner.hpp"
#include "rig_a_reference.hpp"
#include "board_shape.hpp"
#include "shape_fit.hpp"

namespace gridlight {
namespace {

class RigATest : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    pattern_ = new PatternDescriptor(make_pattern({800, 600}, cropped_canvas_size({800, 600})));
    rig_ = new RigCalibration(load_rig(rig_a::dir(GRIDLIGHT_DATA_DIR) + "/calibration.yml").rig);
    views_ = new std::vector<rig_a::ReferenceView>(rig_a::load_reference(GRIDLIGHT_DATA_DIR, *pattern_));
  }
  static void TearDownTestSuite() {
    delete pattern_;
    delete rig_;
    delete views_;
  }
  static cv::Mat frame(int view) { return cv::imread(rig_a::frame_path(GRIDLIGHT_DATA_DIR, view), cv::IMREAD_COLOR); }

  static PatternDescriptor* pattern_;
  static RigCalibration* rig_;
  static std::vector<rig_a::ReferenceView>* views_;
};
PatternDescriptor* RigATest::pattern_ = nullptr;
RigCalibration* RigATest::rig_ = nullptr;
std::vector<rig_a::ReferenceView>* RigATest::views_ = nullptr;

TEST_F(RigATest, ReferenceNodesFoundWithTheirLabels) {
  ASSERT_EQ(views_->size(), 8u);
  GridDecoder decoder(*pattern_);
  decoder.set_rig(*rig_);
  for (const rig_a::ReferenceView& view : *views_) {
    const ScanResult result = decoder.decode(frame(view.view));
    const rig_a::ReferenceScore s = rig_a::score_against_reference(result, view);
    EXPECT_GE(s.found, 0.95 * s.reference) << "view " << view.view;
    EXPECT_GE(s.correct, 0.99 * s.found) << "view " << view.view;
    // The reference lists a filtered subset; the decoder must find far more.
    EXPECT_GE(result.counts.decoded, 2 * s.reference) << "view " << view.view;
    EXPECT_TRUE(result.reason.empty());
  }
}

TEST_F(RigATest, DecodedNodesLieOnTheirEpipolarLinesWithoutTheRigsHelp) {
  // Decoded without the rig, so the epipolar test below checks the labels, not the filter.
  GridDecoder decoder(*pattern_);
  const cv::Matx33d F = rig_->fundamental();
  for (const rig_a::ReferenceView& view : *views_) {
    const ScanResult result = decoder.decode(frame(view.view));
    std::vector<cv::Point2d> cam, prj;
    for (const GridNode& n : result.nodes) cam.push_back(n.cam_px), prj.push_back(n.prj_px);
    const auto cu = undistort_pixels(rig_->camera, cam);
    const auto pu = undistort_pixels(rig_->projector, prj);
    int within = 0, far = 0;
    for (size_t k = 0; k < cu.size(); ++k) {
      const double d = epipolar_distance(F, cu[k], pu[k]);
      within += d <= 1.5;
      far += d > 10.0;  // a wrong label is tens of pixels off
    }
    ASSERT_GT(cu.size(), 0u);
    EXPECT_GE(within, 0.94 * cu.size()) << "view " << view.view;
    // View 7 has a wire-mesh box in front of the board whose reflections of the grid decode
    // consistently but break the epipolar geometry (~28 nodes); only the rig can reject them.
    EXPECT_LE(far, (view.view == 7 ? 0.06 : 0.01) * cu.size()) << "view " << view.view;
  }
}

TEST_F(RigATest, WithTheRigAllDecodedNodesAreNearTheirEpipolarLines) {
  GridDecoder decoder(*pattern_);
  decoder.set_rig(*rig_);
  for (const rig_a::ReferenceView& view : *views_) {
    const ScanResult result = decoder.decode(frame(view.view));
    int within = 0;
    for (const GridNode& n : result.nodes) within += n.epipolar_px <= 1.5;
    EXPECT_GE(within, 0.98 * result.nodes.size()) << "view " << view.view;
  }
}

TEST_F(RigATest, BoardIsPlanar) {
  const Scanner scanner(*pattern_, *rig_);
  for (const rig_a::ReferenceView& view : *views_) {
    const ScanResult result = scanner.scan(frame(view.view));
    const RigidTransform board = RigidTransform::from_rodrigues(view.board_rvec, view.board_tvec);
    const cv::Vec3d normal = board.R * cv::Vec3d(0, 0, 1);
    std::vector<cv::Point3d> points;
    std::map<std::pair<int, int>, cv::Point3d> by_label;
    for (const GridNode& n : result.nodes) {
      if (!n.has_point() || std::abs((cv::Vec3d(n.point) - board.t).dot(normal)) > 20.0) continue;
      points.push_back(n.point);
      by_label[{n.col, n.row}] = n.point;
    }
    ASSERT_GT(points.size(), 200u) << "view " << view.view;
    const shape_fit::PlaneFit plane = shape_fit::fit_plane(points);
    // Over the whole board the board's own bend limits planarity (next test); the decoder's own
    // noise, node against the mean of its four neighbours, is far below.
    EXPECT_LT(plane.rms, 1.3) << "view " << view.view;
    double sum = 0.0;
    int n = 0;
    for (const auto& [key, p] : by_label) {
      auto a = by_label.find({key.first - 1, key.second}), b = by_label.find({key.first + 1, key.second});
      auto c = by_label.find({key.first, key.second - 1}), d = by_label.find({key.first, key.second + 1});
      if (a == by_label.end() || b == by_label.end() || c == by_label.end() || d == by_label.end()) continue;
      const cv::Vec3d mean = (cv::Vec3d(a->second) + cv::Vec3d(b->second) + cv::Vec3d(c->second) + cv::Vec3d(d->second)) * 0.25;
      const double r = (cv::Vec3d(p) - mean).dot(plane.normal);
      sum += r * r, ++n;
    }
    ASSERT_GT(n, 100) << "view " << view.view;
    EXPECT_LT(std::sqrt(sum / n / 1.25), 0.5) << "view " << view.view;
    EXPECT_GT(result.counts.triangles, static_cast<int>(points.size()));
    // The depth map covers the board where the mesh does and agrees with the nodes.
    ASSERT_EQ(result.depth.size(), cv::Size(640, 480));
    EXPECT_GT(cv::countNonZero(result.depth), 20000) << "view " << view.view;
  }
}

// The board's departure from its plane is its own shape: the heights repeat at the same place
// on the board from pose to pose, not at the same camera or projector pixel, and once the shape
// the other views show is subtracted every view is planar within 1 mm (docs/structured_light.md).
TEST_F(RigATest, TheBoardsDepartureFromItsPlaneIsItsOwnShape) {
  const Scanner scanner(*pattern_, *rig_);
  board_shape::Views views;
  for (const rig_a::ReferenceView& view : *views_) {
    const ScanResult result = scanner.scan(frame(view.view));
    views[view.view] =
        board_shape::board_heights(result.nodes, RigidTransform::from_rodrigues(view.board_rvec, view.board_tvec), 20.0);
  }
  ASSERT_EQ(views.size(), 8u);
  int pairs = 0;
  // Measured: 0.67 over 28 pairs on the board, -0.03 in the camera image, 0.01 in the projector's.
  EXPECT_GT(board_shape::median_correlation(views, board_shape::Place::kBoard, 8.0, &pairs), 0.5);
  EXPECT_EQ(pairs, 28);
  EXPECT_LT(std::abs(board_shape::median_correlation(views, board_shape::Place::kImage, 6.0)), 0.2);
  EXPECT_LT(std::abs(board_shape::median_correlation(views, board_shape::Place::kProjector, 10.0)), 0.2);
  for (const auto& [view, nodes] : views) {
    const board_shape::ShapeSubtracted s = board_shape::shape_subtracted(views, view, 10.0);
    EXPECT_GT(s.nodes, static_cast<int>(0.85 * nodes.size())) << "view " << view;
    // Measured 0.47-0.81 mm after, 0.92-1.15 mm before.
    EXPECT_LT(s.after_rms, 0.9) << "view " << view;
    EXPECT_LT(s.after_rms, 0.9 * s.before_rms) << "view " << view;
  }
}

TEST_F(RigATest, TiltedSheetIsPlanarInsideItsRoi) {
  const Scanner scanner(*pattern_, *rig_);
  const ScanResult result = scanner.scan(frame(9));
  const cv::Mat roi = rig_a::load_mask(GRIDLIGHT_DATA_DIR, 9);
  ASSERT_FALSE(roi.empty());
  std::vector<cv::Point3d> inside;
  for (const GridNode& n : result.nodes)
    if (n.has_point() && roi.at<uchar>(cv::Point(cvRound(n.cam_px.x), cvRound(n.cam_px.y)))) inside.push_back(n.point);
  ASSERT_GT(inside.size(), 300u);
  EXPECT_LT(shape_fit::fit_plane(inside).rms, 1.0);
}

TEST_F(RigATest, CylinderReconstructs) {
  // View 10 lies ~2 px off the calibration's epipolar geometry (docs), so the epipolar and
  // reprojection tests are loosened to 4 px for it.
  ScanOptions options;
  options.decoder.max_epipolar_px = 4.0;
  options.reconstruction.max_reprojection_px = 4.0;
  const Scanner scanner(*pattern_, *rig_, options);
  const ScanResult result = scanner.scan(frame(10));
  const cv::Mat roi = rig_a::load_mask(GRIDLIGHT_DATA_DIR, 10);
  std::vector<cv::Point3d> inside;
  for (const GridNode& n : result.nodes)
    if (n.has_point() && roi.at<uchar>(cv::Point(cvRound(n.cam_px.x), cvRound(n.cam_px.y)))) inside.push_back(n.point);
  ASSERT_GT(inside.size(), 200u);
  const shape_fit::CylinderFit cylinder = shape_fit::fit_cylinder(inside);
  EXPECT_LT(cylinder.rms, 2.5);
  EXPECT_GT(cylinder.radius, 100.0);
  EXPECT_LT(cylinder.radius, 300.0);
}

TEST_F(RigATest, DenserGridOfImage11Decodes) {
  GridDecoder decoder(*pattern_);
  const ScanResult result = decoder.decode(frame(11));
  EXPECT_GT(result.counts.decoded, 400);
  // Its labels must be consistent: east neighbours one column on, at a plausible distance.
  std::map<std::pair<int, int>, cv::Point2d> at;
  for (const GridNode& n : result.nodes) at[{n.col, n.row}] = n.cam_px;
  int neighbours = 0, bad = 0;
  for (const auto& [key, p] : at) {
    auto e = at.find({key.first + 1, key.second});
    if (e == at.end()) continue;
    ++neighbours;
    const cv::Point2d d = e->second - p;
    bad += !(d.x > 3.0 && d.x < 30.0 && std::abs(d.y) < 10.0);  // the pillow bends the rows by up to ~8 px
  }
  EXPECT_GT(neighbours, 300);
  EXPECT_LE(bad, 0.005 * neighbours);
}

}  // namespace
}  // namespace gridlight
