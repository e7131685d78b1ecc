#pragma once
// Indexed triangle meshes: the one mesh type shared by the virtual rig, the scan and the renderer.

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace gridlight {

struct TriangleMesh {
  std::vector<cv::Vec3f> vertices;
  std::vector<cv::Vec3i> triangles;    // indices into vertices, counter-clockwise seen from outside
  std::vector<cv::Vec3f> normals;      // per vertex; empty or vertices.size()
  std::vector<cv::Vec2f> uvs;          // per vertex texture coordinates in [0,1]; empty or vertices.size()
  std::vector<cv::Vec3b> colors;       // per vertex BGR; empty or vertices.size()
  std::string texture_path;            // image the uvs refer to (from an OBJ's material), may be empty

  bool empty() const { return triangles.empty(); }
  // Throws InvalidArgument when an index is out of range or an attribute array has the wrong size.
  void check() const;
  // Axis-aligned bounds of the vertices.
  void bounds(cv::Vec3f& min_corner, cv::Vec3f& max_corner) const;
  // Area-weighted vertex normals from the triangles (replaces `normals`).
  void compute_normals();
  // Applies a similarity x -> scale * R x + t to vertices and rotates normals.
  void transform(const cv::Matx33f& R, const cv::Vec3f& t, float scale = 1.0f);
};

struct MeshLoadOptions {
  bool compute_missing_normals = true;
  bool merge_duplicate_vertices = true;
};

// Loads OBJ (with MTL and UVs), PLY (ASCII or binary), STL and other formats Assimp reads. All
// parts of the file are merged into one mesh. Throws FileError naming the file and the problem
// (missing, unreadable, no triangles).
TriangleMesh load_mesh(const std::string& path, const MeshLoadOptions& options = {});

enum class PlyEncoding { kAscii, kBinaryLittleEndian };

// Writes a PLY that MeshLab and Open3D open: vertices (with normals and colours when present) and
// faces. A mesh with no triangles is written as a point cloud. Throws FileError on failure.
void save_ply(const std::string& path, const TriangleMesh& mesh, PlyEncoding encoding = PlyEncoding::kBinaryLittleEndian);

}  // namespace gridlight
