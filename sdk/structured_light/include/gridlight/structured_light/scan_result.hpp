#pragma once
// What one scan of one frame produces: labelled grid nodes, their 3D points, a mesh, a depth map,
// the counts of every filtering step and the time each stage took.

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "gridlight/core/stage_timer.hpp"
#include "gridlight/mesh/triangle_mesh.hpp"

namespace gridlight {

struct GridNode {
  cv::Point2d cam_px;  // sub-pixel crossing position in the camera frame, 0-based, distorted (raw)
  int col = -1;        // vertical stripe index i
  int row = -1;        // horizontal stripe index j
  cv::Point2d prj_px;  // 0-based projector pixel of (col, row), from the pattern descriptor
  // Camera-frame 3D point in rig units; NaN when there is no rig or the point was rejected.
  cv::Point3d point{std::nan(""), std::nan(""), std::nan("")};
  // 0..1: the weaker of the two stripes' colour votes, scaled by how clearly their codes decoded.
  double confidence = 0.0;
  bool amended = false;           // a stripe's own colour disagreed with the code its neighbours fixed
  double epipolar_px = std::nan("");  // distance from the epipolar line in the projector (rig only)
  double reprojection_px = std::nan("");  // worse of camera/projector reprojection error (rig only)

  bool has_point() const { return std::isfinite(point.z); }
};

struct ScanCounts {
  int ridge_samples = 0;   // stripe centre samples found by the ridge detector
  int stripes = 0;         // stripe curves (both directions) after linking
  int candidates = 0;      // stripe crossings found (grid node candidates)
  int decoded = 0;         // nodes carrying a (col, row) label in the result
  int amended = 0;         // decoded nodes whose stripe colour was corrected by the code
  int rejected = 0;        // labelled candidates dropped (undecodable, epipolar, reprojection)
  int rejected_epipolar = 0;
  int rejected_reprojection = 0;
  int triangulated = 0;    // nodes with a 3D point
  int triangles = 0;
};

struct ScanResult {
  std::vector<GridNode> nodes;  // decoded nodes only, sorted by (row, col)
  TriangleMesh mesh;            // vertices = triangulated nodes, triangles from the grid topology
  cv::Mat depth;                // CV_32F camera-sized Z map (rig units), 0 where the mesh does not cover
  ScanCounts counts;
  StageTimings timings;
  // Empty when the scan found a surface; otherwise why not ("no stripes found", ...).
  std::string reason;

  bool empty() const { return nodes.empty(); }
  // "1234 nodes (1300 candidates, 12 amended, 66 rejected), 1200 points, 2100 triangles, 14.2 ms"
  std::string summary() const;
};

}  // namespace gridlight
