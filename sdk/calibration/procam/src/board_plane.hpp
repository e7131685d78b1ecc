#pragma once
// Lifting camera pixels onto a board plane, and board poses seen by both devices of a rig.
#include <opencv2/core.hpp>

#include <vector>

#include "gridlight/geometry/rig.hpp"

namespace gridlight::procam {

// Board-frame point (z = 0) where the camera ray through `cam_px` meets the board plane of
// `cam_from_board`. Returns false when the ray is (nearly) parallel to the plane or meets it
// behind the camera.
bool lift_to_board(const CameraIntrinsics& camera, const RigidTransform& cam_from_board,
                   const cv::Point2d& cam_px, cv::Point3f& board_point);

// Reprojection errors (pixels) of board points in the camera and in the projector.
struct DeviceErrors {
  std::vector<double> camera;
  std::vector<double> projector;
};

DeviceErrors reprojection_errors(const RigCalibration& rig, const RigidTransform& cam_from_board,
                                 const std::vector<cv::Point3f>& board_points,
                                 const std::vector<cv::Point2f>& cam_px, const std::vector<cv::Point2f>& prj_px);

// The board pose that minimises the camera and projector reprojection errors together for a fixed
// rig (Gauss-Newton from `initial`): the pose a joint refinement holds for this view.
RigidTransform refine_board_pose(const RigCalibration& rig, const RigidTransform& initial,
                                 const std::vector<cv::Point3f>& board_points,
                                 const std::vector<cv::Point2f>& cam_px, const std::vector<cv::Point2f>& prj_px);

}  // namespace gridlight::procam
