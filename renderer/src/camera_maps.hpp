#pragma once
// The CPU side of distortion handling: intrinsics at the output size, the undistortion map for the
// background and the canvas plus warp map for distorted content. Maps are per-pixel lookups
// (output pixel -> source pixel, OpenCV coordinates) that the image pass samples.

#include <opencv2/core.hpp>

#include "gridlight/geometry/camera_model.hpp"

namespace gridlight::detail {

// The same camera at another resolution (same field of view): pixel centres map to pixel centres,
// so c' = (c + 0.5) * s - 0.5. Distortion coefficients act on normalized coordinates and stay.
CameraIntrinsics scale_intrinsics(const CameraIntrinsics& intrinsics, cv::Size size);

// For each pixel of the ideal pinhole image `output` (same K as `camera` scaled to its size,
// no distortion), where it lies in the raw image of `camera` (cv::initUndistortRectifyMap), in
// cv::remap's fixed-point form (1/32 px).
struct UndistortionMap {
  cv::Mat xy;    // CV_16SC2
  cv::Mat frac;  // CV_16UC1
};
UndistortionMap undistortion_map(const CameraIntrinsics& camera, const CameraIntrinsics& output);

// Pinhole rendering for distorted output: content is rendered on `canvas` (the output's fx, fy,
// with the principal point shifted and the size grown so the whole distorted field of view fits),
// and `map` says, for each output pixel, which canvas pixel shows the same ray.
struct DistortedContentWarp {
  CameraIntrinsics canvas;  // no distortion
  cv::Mat map;              // CV_32FC2, output size
};
// `max_canvas_side` bounds the canvas (strong wide-angle distortion would ask for a huge one);
// rays beyond it are left without content.
DistortedContentWarp distorted_content_warp(const CameraIntrinsics& output, int max_canvas_side);

// True when the two describe the same camera (all fields equal), for caching maps.
bool same_camera(const CameraIntrinsics& a, const CameraIntrinsics& b);

}  // namespace gridlight::detail
