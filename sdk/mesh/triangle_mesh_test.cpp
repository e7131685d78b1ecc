#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <tuple>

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

// Assimp itself crashes, asserts or hangs on these; they must be plain FileErrors.
TEST(LoadMesh, TruncatedPlyFilesAreFileErrorsNotCrashes) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string binary = kData + "/meshes/igea/igea_tri.ply", ascii = kData + "/meshes/stanford_bunny/bun_zipper_res2.ply";
  auto cut = [&](const std::string& src, size_t bytes, const std::string& name) {
    std::ifstream in(src, std::ios::binary);
    std::string data(bytes, '\0');
    in.read(&data[0], static_cast<std::streamsize>(bytes));
    const auto p = dir / name;
    std::ofstream(p, std::ios::binary).write(data.data(), static_cast<std::streamsize>(in.gcount()));
    return p.string();
  };
  for (const auto& [src, bytes, name] : {std::tuple<std::string, size_t, std::string>{binary, 400, "gl-cut-binary.ply"},
                                         {binary, 100000, "gl-cut-binary-data.ply"},
                                         {ascii, 3000, "gl-cut-ascii.ply"},
                                         {ascii, 100, "gl-cut-header.ply"}}) {
    const std::string p = cut(src, bytes, name);
    EXPECT_THROW(load_mesh(p), FileError) << name;
    std::filesystem::remove(p);
  }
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
