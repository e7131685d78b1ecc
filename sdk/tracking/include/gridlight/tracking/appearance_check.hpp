#pragma once
// Appearance check: does the frame look like the scan's reference view where a pose says it should?
//
// The keypoint evidence a pose is judged on can be fooled twice over on a repetitive pattern: a
// checkerboard fits its own quarter and half turns on as many keypoints as the true pose, and a
// few right correspondences bunched in one part of the image fit a pose tens of degrees off. The
// scan gives a depth to every lit pixel of the reference frame, so a pose predicts the frame's
// intensities, not only where its keypoints are. Small textured patches of the reference, laid on
// the scanned surface (a centre point and a normal each), are projected into the frame and
// compared by zero-mean normalised cross-correlation, which a local gain and offset (light,
// exposure, shading) leave unchanged. A right pose makes most visible patches agree; an alias
// makes only the repeated part agree, not the board's margin or edges; a pose far off, few.
//
// Both images are compared at half resolution (one cv::pyrDown and a small Gaussian), where
// resampling, motion blur and a pose a pixel or two off matter less. A patch is 7x7
// half-resolution samples (14 px of the reference); each sample is the reference pixel's ray met
// with the patch's plane. A patch with nearer scanned surface (other patches) around it in the
// frame is hidden and not counted.
//
// The scores are only compared between poses of one frame (a pose against its rivals): the
// agreeing share of a right pose depends on the scene and the light. On the rig-a warps it is
// 1.0, on the real board pairs 0.56-0.94, and on the virtual rig's head scene, whose light moves
// with the camera (lit-area edges and shadows in the reference do not follow the scene), as low
// as 0.3; no absolute floor separates those from wrong poses.

#include <opencv2/core.hpp>

#include <vector>

#include "gridlight/geometry/camera_model.hpp"
#include "gridlight/geometry/rigid_transform.hpp"

namespace gridlight {

// Half-resolution samples each side of a patch centre (a patch is 2r+1 samples square).
constexpr int kAppearancePatchRadius = 3;

struct AppearancePatch {
  cv::Point2f reference_px;  // centre in the reference frame, full-resolution pixels (even: 2 x half-res)
  cv::Point3f point;         // centre on the scanned surface, world frame
  cv::Vec3f normal;          // unit surface normal there, facing the reference camera
};

struct AppearancePatchOptions {
  int stride = 3;                // half-resolution pixels between candidate centres
  // Standard deviation of the reference samples, grey levels. Low: on the rig-a board the marks
  // that break the checkerboard's half-turn symmetry (sheet edges, pencil lines) are faint.
  double min_contrast = 2.0;
  // Depth must vary by less than this fraction over the patch (no patch across an occluding edge),
  // and the plane fitted to its samples' points must fit them to max_plane_rms of their depth.
  double max_relative_depth_step = 0.02;
  double max_plane_rms = 0.002;
  int max_patches = 2000;        // more are thinned evenly over the image
  // Throws InvalidArgument naming the field.
  void check() const;
};

// Patches of `reference` (CV_8UC1, camera-sized) where `depth` (CV_32F, camera-sized, 0 = no
// surface) covers the whole patch with one smooth piece of surface. Throws InvalidArgument for
// sizes or types that do not match the camera.
std::vector<AppearancePatch> appearance_patches(const cv::Mat& reference, const cv::Mat& depth,
                                                const CameraIntrinsics& camera,
                                                const AppearancePatchOptions& options = {});

struct AppearanceScore {
  int visible = 0;   // patches in front of the camera, facing it, wholly inside the frame
  int agreeing = 0;  // of those, correlating with the frame at the threshold
  double fraction() const { return visible > 0 ? static_cast<double>(agreeing) / visible : 0.0; }
};

// Where the frame shows a patch, found by sliding it around where a pose puts it.
struct AppearanceMatch {
  int patch = 0;        // index into the model's patches
  cv::Point3f point;    // the patch centre, world frame
  cv::Point2f pixel;    // where the frame shows it, full-resolution pixels (distorted, as observed)
  float correlation = 0;
};

struct AppearanceLocation {
  int visible = 0;  // patches placed with room to slide (as AppearanceScore::visible)
  std::vector<AppearanceMatch> matches;
};

struct AppearanceLocateOptions {
  // Half-resolution samples each way the patch is slid (3: 6 px of the frame, under half the
  // rig-a checkerboard's square, so a repeat of the pattern does not come into reach).
  int search_radius = 3;
  double min_correlation = 0.8;
  // The correlation must fall from its peak by at least this per squared sample in every
  // direction: along an edge it hardly falls, and the position there is only known across it.
  double min_curvature = 0.02;
  // ... and no shift two or more samples from the peak may come within this of it.
  double min_peak_margin = 0.05;
  double max_view_angle_deg = 75.0;
  // Throws InvalidArgument naming the field.
  void check() const;
};

// The patches of a map with their samples laid out, ready to score poses against frames.
class AppearanceModel {
 public:
  AppearanceModel() = default;
  AppearanceModel(const std::vector<AppearancePatch>& patches, const cv::Mat& reference, const CameraIntrinsics& camera);

  bool empty() const { return patch_count_ == 0; }
  int size() const { return patch_count_; }

  // The frame as score() takes it: half resolution, CV_32F.
  static cv::Mat half_resolution(const cv::Mat& grey);

  // `frame_half` from half_resolution() of a camera-sized CV_8UC1 frame. A patch is visible when
  // its normal is within max_view_angle_deg of the line of sight and every sample projects inside
  // the frame; it agrees when its correlation is at least min_correlation (a flat frame patch
  // agrees with nothing).
  AppearanceScore score(const cv::Mat& frame_half, const RigidTransform& cam_from_world, double min_correlation,
                        double max_view_angle_deg) const;

  // Each visible patch (as score() counts them, with room to slide) slid over the frame around
  // where `cam_from_world` puts it, on its own sample grid; a patch whose correlation peaks
  // inside the search window, high, alone and sharp gives its centre's observed position, to a
  // fraction of a sample. Pairs for a pose of their own: many more, and spread over all the lit
  // surface in view, than the keypoints a pose started from.
  AppearanceLocation locate(const cv::Mat& frame_half, const RigidTransform& cam_from_world,
                            const AppearanceLocateOptions& options = {}) const;

 private:
  struct Placed {
    int patch;
    cv::Point2f o, ax, ay;  // half-resolution centre and the frame steps of one patch sample
    float depth;
  };
  // The patches in front of the camera, facing it, not hidden, and inside the frame with `margin`
  // samples to spare on every side.
  std::vector<Placed> place(const cv::Mat& frame_half, const RigidTransform& cam_from_world, double max_view_angle_deg,
                            int margin) const;

  CameraIntrinsics camera_;
  int patch_count_ = 0;
  std::vector<cv::Point3f> centres_;
  std::vector<cv::Vec3f> normals_;
  // Per patch, world frame: where the samples (r, 0) and (0, r) lie; within a patch the
  // reference-to-frame mapping is affine to far below a pixel, so three projections place all.
  std::vector<cv::Point3f> x_ends_, y_ends_;
  std::vector<float> reference_;      // per patch: zero-mean samples scaled to unit norm
};

}  // namespace gridlight
