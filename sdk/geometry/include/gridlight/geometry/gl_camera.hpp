#pragma once
// The one place where OpenCV camera conventions meet OpenGL's.
//
// OpenCV camera: x right, y down, z forward (into the scene); pixel (0,0) is the centre of the
// top-left pixel. OpenGL camera: x right, y up, z backward; NDC (-1,-1) is the bottom-left corner
// of the viewport. A renderer that uses these matrices and flips rows on readback (GL row 0 is the
// bottom) puts a 3D point on exactly the pixel cv::projectPoints gives (without distortion).

#include <array>

#include <opencv2/core.hpp>

#include "gridlight/geometry/camera_model.hpp"
#include "gridlight/geometry/rigid_transform.hpp"

namespace gridlight {

// Column-major 4x4, ready for glUniformMatrix4fv(..., GL_FALSE, m.data()).
using GlMatrix = std::array<float, 16>;

// gl_from_cv = diag(1, -1, -1): flips y and z.
cv::Matx44d gl_from_cv_camera();

// View matrix (world to OpenGL eye space) for a cam_from_world pose in OpenCV axes.
cv::Matx44d gl_view_matrix(const RigidTransform& cam_from_world);

// Projection matrix for the intrinsics' fx, fy, cx, cy and image size (distortion ignored: the
// renderer either undistorts the background or distorts content separately).
cv::Matx44d gl_projection_matrix(const CameraIntrinsics& intrinsics, double near_plane,
                                 double far_plane);

GlMatrix to_gl_matrix(const cv::Matx44d& m);

}  // namespace gridlight
