#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cstdint>
#include <filesystem>
#include <fstream>

#include "gridlight/core/error.hpp"
#include "gridlight/mesh/triangle_mesh.hpp"
#include "ply_header_check.hpp"

namespace gridlight {

TriangleMesh load_mesh(const std::string& path, const MeshLoadOptions& options) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw FileError(path, "", "file not found");
  if (fs::is_directory(path, ec)) throw FileError(path, "", "is a folder, expected a mesh file");
  detail::check_ply_complete(path);
  Assimp::Importer importer;
  unsigned flags = aiProcess_Triangulate | aiProcess_SortByPType;
  if (options.merge_duplicate_vertices) flags |= aiProcess_JoinIdenticalVertices;
  const aiScene* scene = importer.ReadFile(path, flags);
  if (scene == nullptr) throw FileError(path, "", std::string("cannot be read as a mesh: ") + importer.GetErrorString());
  TriangleMesh mesh;
  bool all_uvs = true, all_colors = true, all_normals = true;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    all_uvs = all_uvs && am->HasTextureCoords(0);
    all_colors = all_colors && am->HasVertexColors(0);
    all_normals = all_normals && am->HasNormals();
  }
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    const int base = static_cast<int>(mesh.vertices.size());
    for (unsigned i = 0; i < am->mNumVertices; ++i) {
      mesh.vertices.push_back({am->mVertices[i].x, am->mVertices[i].y, am->mVertices[i].z});
      if (all_normals) mesh.normals.push_back({am->mNormals[i].x, am->mNormals[i].y, am->mNormals[i].z});
      if (all_uvs) mesh.uvs.push_back({am->mTextureCoords[0][i].x, am->mTextureCoords[0][i].y});
      if (all_colors) {
        const aiColor4D c = am->mColors[0][i];
        auto to8 = [](float v) { return static_cast<uchar>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f); };
        mesh.colors.push_back({to8(c.b), to8(c.g), to8(c.r)});
      }
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;
      mesh.triangles.push_back({base + static_cast<int>(face.mIndices[0]), base + static_cast<int>(face.mIndices[1]),
                                base + static_cast<int>(face.mIndices[2])});
    }
    if (all_uvs && mesh.texture_path.empty() && scene->mMaterials != nullptr && am->mMaterialIndex < scene->mNumMaterials) {
      aiString tex;
      if (scene->mMaterials[am->mMaterialIndex]->GetTexture(aiTextureType_DIFFUSE, 0, &tex) == AI_SUCCESS) {
        mesh.texture_path = (fs::path(path).parent_path() / tex.C_Str()).string();
      }
    }
  }
  if (mesh.triangles.empty()) throw FileError(path, "", "contains no triangles");
  if (mesh.normals.empty() && options.compute_missing_normals) mesh.compute_normals();
  try {
    mesh.check();
  } catch (const InvalidArgument& e) {
    throw FileError(path, "", e.what());
  }
  return mesh;
}

void save_ply(const std::string& path, const TriangleMesh& mesh, PlyEncoding encoding) {
  mesh.check();
  const bool binary = encoding == PlyEncoding::kBinaryLittleEndian;
  std::ofstream out(path, binary ? std::ios::binary : std::ios::out);
  if (!out) throw FileError(path, "", "cannot be written");
  const bool has_normals = !mesh.normals.empty(), has_colors = !mesh.colors.empty();
  out << "ply\nformat " << (binary ? "binary_little_endian" : "ascii") << " 1.0\ncomment written by Gridlight\n";
  out << "element vertex " << mesh.vertices.size() << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (has_normals) out << "property float nx\nproperty float ny\nproperty float nz\n";
  if (has_colors) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (!mesh.triangles.empty()) out << "element face " << mesh.triangles.size() << "\nproperty list uchar int vertex_indices\n";
  out << "end_header\n";
  // PLY binary is little-endian; so is every platform Gridlight builds for (x86-64, arm64).
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const cv::Vec3f& v = mesh.vertices[i];
    if (binary) {
      out.write(reinterpret_cast<const char*>(v.val), sizeof(float) * 3);
      if (has_normals) out.write(reinterpret_cast<const char*>(mesh.normals[i].val), sizeof(float) * 3);
      if (has_colors) {
        const uchar rgb[3] = {mesh.colors[i][2], mesh.colors[i][1], mesh.colors[i][0]};
        out.write(reinterpret_cast<const char*>(rgb), 3);
      }
    } else {
      out << v[0] << ' ' << v[1] << ' ' << v[2];
      if (has_normals) out << ' ' << mesh.normals[i][0] << ' ' << mesh.normals[i][1] << ' ' << mesh.normals[i][2];
      if (has_colors) out << ' ' << int(mesh.colors[i][2]) << ' ' << int(mesh.colors[i][1]) << ' ' << int(mesh.colors[i][0]);
      out << '\n';
    }
  }
  for (const auto& t : mesh.triangles) {
    if (binary) {
      const uint8_t three = 3;
      out.write(reinterpret_cast<const char*>(&three), 1);
      out.write(reinterpret_cast<const char*>(t.val), sizeof(int) * 3);
    } else {
      out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
    }
  }
  out.flush();
  if (!out) throw FileError(path, "", "write failed (disk full?)");
}

}  // namespace gridlight
