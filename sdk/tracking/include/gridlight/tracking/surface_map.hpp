#pragma once
// SurfaceMap: the reference view of a scan, as the tracker matches against it.
//
// After a scan, the reference frame (same pose as the pattern frame, pattern off or white light)
// is run through the feature detector; every keypoint gets a 3D point by interpolating the
// scanned depth map at its sub-pixel position (bilinear over the four surrounding pixels) and
// back-projecting through the camera model. A keypoint is dropped when any of those four pixels is
// off the surface (depth 0) or when the depth inside its support window varies by more than
// `max_relative_depth_step` (a depth discontinuity: the blob straddles an occluding edge and its
// 3D point would belong to neither side).
//
// Plane extension (from a scan, `extension_gap_spacings` > 0): the scan's mesh stops short of the
// decoded nodes' hull and leaves holes, so many reference keypoints just outside it have no depth.
// Such a keypoint is anchored on a plane fitted to the triangulated nodes around it, but only when
// the nearest node lies within `extension_gap_spacings` node spacings (the scan's median distance
// between neighbouring nodes), at least `extension_min_nodes` nodes lie within
// `extension_radius_spacings` spacings and spread in both image directions, and the plane fits
// them to `extension_max_rms` of their depth: a local extrapolation over a flat piece of
// surface, never across a fold or an occluding edge (those nodes do not fit one plane).
//
// World frame = the camera frame at scan time (OpenCV axes: x right, y down, z forward), in the
// rig's units. The map is a value type: copy it, save it, load it on another run.

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include <string>
#include <vector>

#include "gridlight/geometry/camera_model.hpp"
#include "gridlight/tracking/appearance_check.hpp"
#include "gridlight/structured_light/scan_result.hpp"

namespace gridlight {

struct SurfaceMapOptions {
  // Depth must vary by less than this fraction of the keypoint's depth over the window below.
  double max_relative_depth_step = 0.02;
  // Half-side of the depth-consistency window, pixels (clamped to at least 1).
  int discontinuity_radius_px = 3;
  // A map with fewer 3D-anchored keypoints than this is refused (InvalidArgument).
  int min_points = 30;
  // Plane extension (see above); 0 turns it off. Only the ScanResult overload has the nodes.
  double extension_gap_spacings = 1.0;
  double extension_radius_spacings = 2.5;
  int extension_min_nodes = 8;
  // Plane-fit RMS (along the normal) over the median node depth. At 0.002 a curved patch of the
  // scanned head's cheek (0.19 %) extrapolated a keypoint 0.53 % off; the rig-a boards' patches
  // fit far below either (their maps are the same at both).
  double extension_max_rms = 0.0015;
  // Textured patches of the reference laid on the scanned surface, for the appearance check
  // (appearance_check.hpp).
  AppearancePatchOptions appearance;

  // Throws InvalidArgument naming the field.
  void check() const;
};

struct SurfaceMap {
  CameraIntrinsics camera;             // the camera the reference frame (and every tracked frame) came from
  std::string units = "mm";            // unit of `points`
  std::string detector;                // cv::Feature2D::getDefaultName() of the detector that built it
  cv::Mat reference;                   // CV_8UC1 reference frame (grey), camera-sized
  std::vector<cv::KeyPoint> keypoints; // reference keypoints that have a 3D point
  cv::Mat descriptors;                 // one row per keypoint (CV_32F for SURF/SIFT, CV_8U for binary)
  std::vector<cv::Point3f> points;     // world (= scan camera) frame, one per keypoint
  // Textured reference patches on the scanned surface (appearance_check.hpp); empty for a map
  // built without them (a version-1 file): its poses are then not checked for appearance.
  std::vector<AppearancePatch> patches;

  std::size_t size() const { return keypoints.size(); }
  bool empty() const { return keypoints.empty(); }
  // Throws InvalidArgument when the parallel arrays disagree in length or the camera is unusable.
  void check() const;
};

// Counts of map building, for logs and tests.
struct SurfaceMapStats {
  int detected = 0;          // keypoints from the detector
  int off_surface = 0;       // dropped: a neighbouring depth pixel is 0
  int discontinuity = 0;     // dropped: depth step inside the window
  int kept = 0;              // includes `extended`
  int extended = 0;          // kept off the mesh, anchored on a local plane of scanned nodes
};

// Depth (Z) at a sub-pixel position, bilinear; returns false when any of the four pixels is not on
// the surface (<= 0 or not finite) or the position is outside the map.
bool interpolate_depth(const cv::Mat& depth, const cv::Point2f& pixel, double* z);

// Builds the map. `reference` is the frame at scan pose (CV_8UC1/3/4, camera-sized); `depth` a
// CV_32F camera-sized Z map (0 = no surface), e.g. ScanResult::depth. Throws InvalidArgument for
// mismatched sizes or types, and when fewer than options.min_points keypoints have a 3D point.
SurfaceMap build_surface_map(const cv::Mat& reference, const cv::Mat& depth, const CameraIntrinsics& camera,
                             cv::Feature2D& detector, const SurfaceMapOptions& options = {},
                             SurfaceMapStats* stats = nullptr, const std::string& units = "mm");

// The same from a scan: uses scan.depth (a scan without one is refused: InvalidArgument), and the
// scan's triangulated nodes for the plane extension.
SurfaceMap build_surface_map(const cv::Mat& reference, const ScanResult& scan, const CameraIntrinsics& camera,
                             cv::Feature2D& detector, const SurfaceMapOptions& options = {},
                             SurfaceMapStats* stats = nullptr, const std::string& units = "mm");

// Map files: cv::FileStorage (YAML/XML/JSON by extension, ".gz" allowed) with `format:
// gridlight-surface-map` and `version`; the reference image is stored PNG-encoded. Saving writes
// a temporary file and renames it. Loading validates everything and throws FileError naming the
// file, the key and the problem (missing key, wrong version, arrays of different lengths, ...).
// Version 2 adds the appearance patches (`patch_count`, `patches`); version 1 files still load,
// without them.
constexpr int kSurfaceMapFormatVersion = 2;
void save_surface_map(const std::string& path, const SurfaceMap& map);
SurfaceMap load_surface_map(const std::string& path);

}  // namespace gridlight
