#pragma once
// Joint refinement of both devices, the extrinsics, every board pose and (optionally) every board
// point: a Levenberg-Marquardt bundle adjustment with the points eliminated by Schur complement.
//
// Why points: a real calibration board is not perfectly flat (a poster on foam board bends by a
// millimetre or so), and a strictly planar model pushes that bending into the intrinsics. Each
// board point may move away from where it was lifted, held there by a Gaussian prior of
// `point_sigma` (rig units); this is the model of the reference tool's bundle adjustment
// ("imperfect planar targets"), with a plain Gaussian prior instead of its vanishing one.
#include <opencv2/core.hpp>

#include <vector>

#include "gridlight/geometry/rig.hpp"

namespace gridlight::procam {

struct BundleView {
  RigidTransform cam_from_board;
  std::vector<cv::Point3f> board;  // adjusted in place when points are refined
  std::vector<cv::Point2f> cam, prj;
  // Camera-only observations of exactly known board points (the printed checkerboard's corners,
  // seen in the white-light image of the same pose): they tie each pose and the camera to the
  // board's metric layout. Never moved.
  std::vector<cv::Point3f> corner_board;
  std::vector<cv::Point2f> corners;
};

// Which intrinsics of one device the adjustment holds where they start.
struct BundleLens {
  bool tangential = true;   // false: p1, p2 held (at 0 when they start there)
  bool tie_fy_to_fx = false;  // fy = fx throughout
  bool fix_principal_point = false;
};

struct BundleOptions {
  bool refine_points = true;
  double point_sigma = 1.0;  // prior on each point's move, rig units
  bool points_slide = false;  // the prior holds only the move along the board normal (board z)
  int distortion_coefficients = 4;
  BundleLens camera, projector;
  double projector_weight = 1.0;  // of the projector residuals' squares
  double huber_px = 0.0;          // per node and device; 0: least squares
  int max_iterations = 60;
  // Weigh each group of residuals (node pixels in both devices, checkerboard corners, board-point
  // moves) by the inverse of its noise level, the levels estimated from the residuals themselves
  // (variance component estimation: each group's sum of squares over its redundancy, re-solved
  // until the levels settle). Without it every pixel residual counts as if its noise were 1 px
  // and point_sigma is the prior's scale against that.
  bool estimate_noise = false;
  int max_noise_rounds = 10;
  // Each view's board may bend: a polynomial height of the board coordinates (terms of degree 2
  // to this; 0: none) that its nodes and its checkerboard corners both lie on, estimated with
  // the rest. The nodes' own moves (point_sigma) are then about that shape.
  int board_shape_degree = 0;
};

// Noise levels of the residual groups: those the final solve weighed with (estimated, or the
// fixed 1 px / point_sigma when not estimated).
struct NoiseLevels {
  double node_px = 1.0;    // a node's pixel, in either device
  double corner_px = 1.0;  // a checkerboard corner
  double point = 1.0;      // a board point's move from where it was lifted (rig units)
};

struct BundleResult {
  double camera_rms_px = 0.0;
  double projector_rms_px = 0.0;
  double stereo_rms_px = 0.0;  // over both devices' residuals together
  double point_shift_rms = 0.0;  // how far the points moved (rig units), the shape included
  double corner_rms_px = 0.0;    // the checkerboard corners (0 when there are none)
  int iterations = 0;
  NoiseLevels noise;  // what the final solve weighed the residuals with
};

BundleResult bundle_adjust(RigCalibration& rig, std::vector<BundleView>& views, const BundleOptions& options);

// Pinhole with OpenCV's k1 k2 p1 p2 [k3] distortion, for a point in the device frame.
cv::Point2d project_point(const CameraIntrinsics& device, const cv::Vec3d& p);

}  // namespace gridlight::procam
