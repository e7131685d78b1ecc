#pragma once
// Reconstruction: decoded nodes -> 3D points, a surface mesh from the grid topology and a dense
// depth map over the camera image.
//
// Triangulation is the rig's midpoint method on undistorted rays (camera pixel and the node's
// exact projector pixel, both undistorted through their own models). A point whose reprojection
// misses its camera or projector pixel by more than max_reprojection_px is rejected: with a
// correct label both rays nearly meet, so a large miss means a mislabelled or mislocated node.
//
// The mesh joins grid neighbours: each quad (i,j) (i+1,j) (i+1,j+1) (i,j+1) whose corners all have
// points becomes two triangles, and a triangle is dropped when its corners' depths differ by more
// than max_depth_jump of their mean: neighbours on the grid are not neighbours on the surface
// across an occlusion edge. The depth map is that mesh rasterised in the camera image, inverse
// depth interpolated linearly (exact for each planar triangle under perspective).

#include <opencv2/core.hpp>

#include <string>

#include "gridlight/geometry/rig.hpp"
#include "gridlight/structured_light/scan_result.hpp"

namespace gridlight {

struct ReconstructionOptions {
  double max_reprojection_px = 2.0;
  double max_depth_jump = 0.05;  // fraction of the mean depth of a triangle's corners
  bool depth_map = true;
  // Throws InvalidArgument naming the field.
  void check() const;
};

// Fills point/reprojection_px of result.nodes, result.mesh, result.depth (camera image size),
// the counts (triangulated, rejected_reprojection, triangles) and the timings.
void reconstruct(const RigCalibration& rig, const ReconstructionOptions& options, ScanResult& result);

// Point cloud of the triangulated nodes as PLY (vertex colour = the node's confidence, grey).
void save_scan_points_ply(const std::string& path, const ScanResult& result);
// The mesh as PLY (MeshLab, Open3D).
void save_scan_mesh_ply(const std::string& path, const ScanResult& result);
// CSV with header cam_x,cam_y,col,row,prj_x,prj_y,x,y,z,confidence (0-based pixels; x,y,z empty
// when the node has no 3D point). Throws FileError when the file cannot be written.
void save_scan_nodes_csv(const std::string& path, const ScanResult& result);

}  // namespace gridlight
