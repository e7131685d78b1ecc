#include "ply_header_check.hpp"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "gridlight/core/error.hpp"

namespace gridlight::detail {
namespace {

int type_size(const std::string& t) {
  static const std::map<std::string, int> sizes = {
      {"char", 1},  {"uchar", 1},  {"int8", 1},   {"uint8", 1},   {"short", 2}, {"ushort", 2},
      {"int16", 2}, {"uint16", 2}, {"int", 4},    {"uint", 4},    {"int32", 4}, {"uint32", 4},
      {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
  const auto it = sizes.find(t);
  return it == sizes.end() ? -1 : it->second;
}

struct Element {
  std::string name;
  uint64_t count = 0;
  uint64_t fixed_bytes = 0;      // bytes of its scalar properties
  uint64_t min_list_bytes = 0;   // each list contributes at least its count field
};

}  // namespace

void check_ply_complete(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "", "cannot be opened");
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) return;  // not PLY: Assimp decides
  std::string format;
  std::vector<Element> elements;
  bool ended = false;
  // A real header is a few hundred bytes; a missing end_header must not make us read forever.
  for (int lines = 0; lines < 10000 && std::getline(in, line); ++lines) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ss(line);
    std::string word;
    ss >> word;
    if (word == "format") {
      ss >> format;
    } else if (word == "element") {
      Element e;
      ss >> e.name >> e.count;
      if (!ss) throw FileError(path, "header", "malformed element line '" + line + "'");
      elements.push_back(e);
    } else if (word == "property" && !elements.empty()) {
      std::string type;
      ss >> type;
      if (type == "list") {
        std::string count_type;
        ss >> count_type;
        const int s = type_size(count_type);
        if (s < 0) throw FileError(path, "header", "unknown list count type '" + count_type + "'");
        elements.back().min_list_bytes += static_cast<uint64_t>(s);
      } else {
        const int s = type_size(type);
        if (s < 0) throw FileError(path, "header", "unknown property type '" + type + "'");
        elements.back().fixed_bytes += static_cast<uint64_t>(s);
      }
    } else if (word == "end_header") {
      ended = true;
      break;
    }
  }
  if (!ended) throw FileError(path, "header", "no end_header: the file is truncated or not a PLY");
  const std::streamoff data_start = in.tellg();
  const uint64_t size = std::filesystem::file_size(path);
  if (format == "ascii") {
    // Every element instance is one non-empty line.
    uint64_t needed = 0;
    for (const auto& e : elements) needed += e.count;
    uint64_t have = 0;
    while (have < needed && std::getline(in, line)) {
      if (line.find_first_not_of(" \t\r") != std::string::npos) ++have;
    }
    if (have < needed) {
      throw FileError(path, "", "truncated: the header declares " + std::to_string(needed) + " data lines, the file has " +
                                    std::to_string(have));
    }
    return;
  }
  uint64_t needed = 0;
  for (const auto& e : elements) needed += e.count * (e.fixed_bytes + e.min_list_bytes);
  if (data_start < 0 || size < static_cast<uint64_t>(data_start) + needed) {
    throw FileError(path, "", "truncated: the header declares at least " + std::to_string(needed) + " bytes of data, the file has " +
                                  std::to_string(data_start < 0 ? 0 : size - static_cast<uint64_t>(data_start)));
  }
}

}  // namespace gridlight::detail
