#pragma once
// Projector-camera calibration from the colour grid: one white-light image and one colour-grid
// image per pose of a planar board with a printed checkerboard.
//
// Method (each stage timed in ProcamCalibration::timings):
//  1. board      The checkerboard's inner corners in the white-light image
//                (cv::findChessboardCorners + cv::cornerSubPix; cv::findChessboardCornersSB as
//                the fallback), ordered from the dark end (see procam_observation.cpp). Views
//                without a board, or with a different board size, are skipped with the reason.
//  2. camera     cv::calibrateCamera on the corners (square pixels by default): camera
//                intrinsics and one board pose per view. Views that reproject far worse than the rest are dropped and the camera
//                is recalibrated (a mis-ordered corner set would otherwise bend it).
//  3. grid       The colour-grid image decoded by GridDecoder (no rig yet: we are making it).
//                Nodes are kept only where the white-light image is bright around them: on the
//                printed dark squares the stripes lose contrast and their crossings shift, which
//                is also why the reference calibration used a filtered subset.
//  4. lift       Each node's camera ray meets the board plane of its view (ray-plane
//                intersection): a 3D board point seen by both devices. Wrongly labelled nodes are
//                removed per view by a RANSAC homography between the board plane and the
//                projector (the board is planar, so the mapping is one to a few pixels of lens
//                distortion).
//  5. projector  cv::calibrateCamera on (board point, projector pixel): projector intrinsics.
//  6. stereo     cv::stereoCalibrate on (board point, camera pixel, projector pixel) starting
//                from both intrinsics, refining all of them and the extrinsics together; nodes
//                whose reprojection error is an outlier (median + k * MAD, in either device) are
//                dropped and the refinement repeated; a view left with too few nodes is skipped.
//  7. bundle     A bundle adjustment of everything above plus every board point, each held near
//                where it was lifted by a prior (a real board is not flat to the millimetre; the
//                reference tool does the same). With refine_board_points off, it only polishes
//                the planar solution. The checkerboard corners take part too (camera only, at
//                their printed positions), tying poses and camera to the board's metric layout.
// Pixels are 0-based (OpenCV) throughout; save_rig converts for the ProCamCalib format.

#include <opencv2/core.hpp>

#include <functional>
#include <string>
#include <vector>

#include "gridlight/core/stage_timer.hpp"
#include "gridlight/geometry/rig.hpp"
#include "gridlight/structured_light/grid_decoder.hpp"
#include "gridlight/structured_light/pattern.hpp"

namespace gridlight {

// The printed checkerboard, counted in squares as calib-info.yml does (boardSize [7, 10]).
struct BoardSpec {
  cv::Size squares{7, 10};  // squares along x (columns) and y (rows)
  double square_size = 24.0;  // in rig units (mm)

  // Inner corners OpenCV looks for: one fewer than the squares in each direction.
  cv::Size inner_corners() const { return {squares.width - 1, squares.height - 1}; }
  // Corner positions in the board frame (z = 0), row by row, matching inner_corners().
  std::vector<cv::Point3f> corner_points() const;
  // Throws InvalidArgument naming the field.
  void check() const;
};

struct ProcamCalibrationOptions {
  BoardSpec board;
  cv::Size projector_size;  // required: the projector image (e.g. 800 x 600)
  cv::Size canvas_size;     // empty: dense pattern; else the cropped variant's canvas (1920 x 1440)
  GridDecoderOptions decoder;

  // Stage 2: a view whose checkerboard RMS exceeds max(this, camera_outlier_factor * median)
  // is dropped from the camera calibration (and from the rig).
  double max_board_rms_px = 1.0;
  double camera_outlier_factor = 3.0;
  // Stage 3: a node is kept when the darkest white-light pixel within white_window_px of it is at
  // least min_white_fraction of the board's bright level (robust 90th percentile of the view).
  int white_window_px = 3;
  double min_white_fraction = 0.6;
  // Stage 4: RANSAC threshold of the board-to-projector homography, projector pixels.
  double homography_threshold_px = 3.0;
  // Stage 6: a node is an outlier when its camera or projector error exceeds
  // median + outlier_mad_factor * 1.4826 * MAD (and at least min_outlier_px).
  double outlier_mad_factor = 3.0;
  double min_outlier_px = 0.5;
  int outlier_rounds = 3;
  // Stage 7 (bundle adjustment): each board point may leave the plane it was lifted onto, held by
  // a Gaussian prior of board_point_sigma (rig units): real boards are not flat to a millimetre.
  // false keeps the board strictly planar.
  bool refine_board_points = true;
  double board_point_sigma = 1.0;
  // The checkerboard corners join the bundle adjustment as camera observations of exactly known
  // board points, at the same pose as the grid nodes (both images show one pose).
  bool refine_with_corners = true;
  // A view needs this many nodes left after filtering to join the projector and stereo stages.
  int min_nodes_per_view = 15;
  // Fewer usable views than this is an error (3 is the least that fixes a pinhole from planes).
  int min_views = 3;
  // Distortion model of both devices: 4 (k1, k2, p1, p2; ProCamCalib's) or 5 (+ k3).
  int distortion_coefficients = 4;
  // What each device's model holds fixed (studied in docs/calibration.md, "Model choices").
  struct LensModel {
    bool tangential = true;            // p1, p2 free (false: held at 0)
    bool fix_aspect_ratio = false;     // fy = fx (square pixels)
    bool fix_principal_point = false;  // (cx, cy) held at the image centre
  };
  // The camera's pixels are square by default: fy free did not predict held-out views better
  // on rig-a (docs/calibration.md); the projector's fy stays free (holding it predicted worse).
  LensModel camera_lens{true, true, false}, projector_lens;
  // Stage 1: the checkerboard detector tried first, the other being the fallback. true:
  // cv::findChessboardCornersSB; false: cv::findChessboardCorners + cv::cornerSubPix with a
  // window of corner_subpix_window px (half size).
  // The classic one by default: its corners fit the camera model better on held-out views.
  bool sector_corner_detector = false;
  int corner_subpix_window = 5;
  // Stage 7: the weight of the projector residuals against the camera's (1: equal pixels).
  double projector_weight = 1.0;
  // Stage 7: Huber loss on each node's residual per device (px; 0: least squares).
  double huber_px = 0.0;
  // Stage 7: false holds each board point near its lifted position in all three axes (the
  // board_point_sigma prior); true holds only its distance from the board plane, leaving its
  // place on the board free (where a projector ray meets the board is not known in advance).
  // Needs refine_with_corners for the metric scale.
  bool board_points_slide = false;
  // Stage 7: weigh the node pixels (one level for both devices), the checkerboard corners and
  // the board points' moves off the board each by its own noise level, estimated from the data
  // (variance component estimation), instead of counting every pixel as 1 px of noise against
  // board_point_sigma, which is then only the starting value. Needs board_points_slide: with a
  // prior on all three axes the estimated levels stay near where they start (rig-a: node and
  // point levels of 0.10-0.32 px and 0.26-0.63 mm from starts of 0.3-8 mm): nothing fixes them.
  // projector_weight must be 1. Off by default: see docs/calibration.md, "A bent board".
  bool estimate_noise_levels = false;
  // Stage 7: each view's board bends into a polynomial height of the board coordinates (terms of
  // total degree 2 to this; 0: none) that its grid nodes and its checkerboard corners both lie
  // on, estimated with the rest (a planar checkerboard model bends the lenses instead: on
  // synthetic boards bent by 1 mm it moves the principal points by tens of pixels). Off by
  // default: on rig-a, with sliding points, it flattens the sheet of view 09 but predicts
  // held-out boards worse (docs/calibration.md, "A bent board").
  int board_shape_degree = 0;

  // Throws InvalidArgument naming the field.
  void check() const;
};

// One board pose as images. An empty image means it is missing; `missing` says why (file not
// found, unreadable), and the view is skipped with that reason.
struct ProcamViewImages {
  int id = 0;            // e.g. the NN of colorGridNN.png
  cv::Mat white;         // white-light image, CV_8UC3 BGR or CV_8UC1
  cv::Mat grid;          // colour-grid image, CV_8UC3 BGR
  std::string missing;   // why an image is empty (filled by the folder loader)
};

// What the images of one view gave, before any calibration: the input of stages 2-6. Exposed so
// the numerical stages can be run (and tested) without images.
struct ProcamNode {
  cv::Point2d cam_px;      // 0-based, distorted
  cv::Point2d prj_px;      // 0-based projector pixel of the node
  double white_fraction = 1.0;  // darkest white-light level around it / the board's bright level
};

struct ProcamViewObservations {
  int id = 0;
  std::vector<cv::Point2f> corners;  // inner corners, in BoardSpec::corner_points() order
  std::vector<ProcamNode> nodes;     // decoded grid nodes
  int decoded_nodes = 0;             // what the decoder returned before the white-level filter
};

struct ProcamViewErrors {
  int id = 0;
  double board_rms_px = 0.0;      // checkerboard corners, camera calibration (stage 2)
  double camera_rms_px = 0.0;     // grid nodes in the camera after the stereo refinement
  double projector_rms_px = 0.0;  // grid nodes in the projector after the stereo refinement
  double stereo_rms_px = 0.0;     // both devices together
  int corners = 0;
  int nodes_decoded = 0;  // by the grid decoder
  int nodes_bright = 0;   // after the white-light filter
  int nodes_used = 0;     // in the final refinement
};

struct SkippedView {
  int id = 0;
  std::string reason;
};

// The noise level of each residual group in the final adjustment: estimated from the data with
// ProcamCalibrationOptions::estimate_noise_levels, else the fixed 1 px and board_point_sigma.
struct ProcamResidualNoise {
  double node_px = 1.0;      // a grid node's pixel, in either device
  double corner_px = 1.0;    // a checkerboard corner
  double board_point = 1.0;  // a board point's move off where it was lifted (rig units)
};

struct ProcamCalibration {
  RigCalibration rig;
  std::vector<ProcamViewErrors> views;  // the views used, in input order
  std::vector<SkippedView> skipped;     // the views left out, with why
  std::vector<RigidTransform> cam_from_board;  // board pose per used view (final refinement)
  double board_rms_px = 0.0;      // over all corners of the used views
  double camera_rms_px = 0.0;     // over all nodes used
  double projector_rms_px = 0.0;
  double stereo_rms_px = 0.0;     // both devices, after the bundle adjustment
  double planar_stereo_rms_px = 0.0;  // both devices, strictly planar board (cv::stereoCalibrate)
  double board_point_shift_rms = 0.0;  // how far the bundle adjustment moved the board points
  ProcamResidualNoise noise;           // what the bundle adjustment weighed each residual with
  int nodes_used = 0;
  int outliers_removed = 0;
  StageTimings timings;

  // "8 views (0 skipped), 1123 nodes, RMS camera 0.21 px, projector 0.24 px, stereo 0.23 px".
  std::string summary() const;
};

// Called once per view after its images are processed (stages 1 and 3), for progress output:
// `observations` is what was found, `skipped_reason` is non-empty when the view is left out.
using ProcamProgress =
    std::function<void(const ProcamViewObservations& observations, const std::string& skipped_reason)>;

// Stage 1 alone: the board's inner corners in a white-light image (BGR or grey), in
// BoardSpec::corner_points() order and oriented from the dark end; empty when not found.
std::vector<cv::Point2f> find_board_corners(const cv::Mat& white, const BoardSpec& board);
// The same with the detector options.sector_corner_detector / corner_subpix_window choose.
std::vector<cv::Point2f> find_board_corners(const cv::Mat& white, const ProcamCalibrationOptions& options);

// Stages 1 and 3 for one view: finds the board and decodes the grid. Returns the reason the view
// cannot be used (empty when it can).
std::string observe_procam_view(const ProcamViewImages& images, const GridDecoder& decoder,
                                const ProcamCalibrationOptions& options,
                                ProcamViewObservations& observations);

// The whole calibration from images. Throws InvalidArgument for bad options, InvalidState when
// fewer than options.min_views views are usable (the message lists every skipped view and why).
ProcamCalibration calibrate_procam(const std::vector<ProcamViewImages>& views,
                                   const ProcamCalibrationOptions& options,
                                   const ProcamProgress& progress = {});

// Stages 2, 4, 5 and 6 from observations. `camera_size` is the camera image size. `skipped`
// carries views already left out (they are reported in the result).
ProcamCalibration calibrate_procam(const std::vector<ProcamViewObservations>& views, cv::Size camera_size,
                                   const ProcamCalibrationOptions& options,
                                   std::vector<SkippedView> skipped = {});

}  // namespace gridlight
