#pragma once
// Assimp crashes (binary) or asserts (ASCII) on a PLY cut short, and hangs on one cut inside its
// header. Reading the header ourselves and checking the file is long enough for what it declares
// turns all three into a FileError before Assimp sees the file.

#include <string>

namespace gridlight::detail {

// Throws FileError when `path` (a .ply file) has no complete header or is shorter than its
// elements need. Only counts and sizes are checked; Assimp still parses the content.
void check_ply_complete(const std::string& path);

}  // namespace gridlight::detail
