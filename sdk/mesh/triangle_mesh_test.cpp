#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "gridlight/core/error.hpp"
#include "gridlight/mesh/triangle_mesh.hpp"

namespace gridlight {
namespace {

const std::string kData = GRIDLIGHT_DATA_DIR;

TEST(LoadMesh, ReadsAsciiPlyBinaryPlyAndTexturedObj) {
  const TriangleMesh bunny = load_mesh(kData + "/meshes/stanford_bunny/bun_zipper.ply");
  EXPECT_EQ(bunny.triangles.size(), 69451u);
  EXPECT_EQ(bunny.normals.size(), bunny.vertices.size());
  const TriangleMesh head = load_mesh(kData + "/meshes/lee_perry_smith_head/LeePerrySmith.obj");
  EXPECT_GT(head.triangles.size(), 10000u);
  EXPECT_EQ(head.uvs.size(), head.vertices.size());
  EXPECT_NE(head.texture_path.find("Map-COL.jpg"), std::string::npos) << head.texture_path;
}

TEST(LoadMesh, MissingOrMalformedFilesGiveFileErrors) {
  EXPECT_THROW(load_mesh("/nonexistent/mesh.ply"), FileError);
  const auto p = std::filesystem::temp_directory_path() / "gridlight-bad-mesh.ply";
  std::ofstream(p) << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n";
  EXPECT_THROW(load_mesh(p.string()), FileError);
  std::filesystem::remove(p);
}

TEST(SavePly, RoundTripsThroughTheLoaderInBothEncodings) {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0.5f}};
  m.triangles = {{0, 1, 2}, {1, 3, 2}};
  m.colors = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {10, 20, 30}};
  m.compute_normals();
  for (auto enc : {PlyEncoding::kAscii, PlyEncoding::kBinaryLittleEndian}) {
    const auto p = std::filesystem::temp_directory_path() / "gridlight-roundtrip.ply";
    save_ply(p.string(), m, enc);
    MeshLoadOptions o;
    o.merge_duplicate_vertices = false;
    const TriangleMesh back = load_mesh(p.string(), o);
    ASSERT_EQ(back.vertices.size(), 4u);
    ASSERT_EQ(back.triangles.size(), 2u);
    EXPECT_NEAR(back.vertices[3][2], 0.5f, 1e-6);
    ASSERT_EQ(back.colors.size(), 4u);
    EXPECT_EQ(back.colors[0], m.colors[0]);
    std::filesystem::remove(p);
  }
}

TEST(TriangleMesh, CheckCatchesBadIndicesAndAttributeSizes) {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 3}};
  EXPECT_THROW(m.check(), InvalidArgument);
  m.triangles = {{0, 1, 2}};
  m.uvs = {{0, 0}};
  EXPECT_THROW(m.check(), InvalidArgument);
  m.uvs.clear();
  EXPECT_NO_THROW(m.check());
}

}  // namespace
}  // namespace gridlight
