find_package(assimp REQUIRED)

gridlight_add_library(gridlight_mesh
  SOURCES src/triangle_mesh.cpp src/mesh_io.cpp src/ply_header_check.cpp
  PUBLIC_LINKS gridlight_core opencv_core
  PRIVATE_LINKS assimp::assimp)

gridlight_add_test(mesh_test
  SOURCES triangle_mesh_test.cpp
  LINKS gridlight_mesh)
