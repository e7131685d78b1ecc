#include "gridlight/core/error.hpp"

namespace gridlight {

FileError::FileError(const std::string& path, const std::string& key, const std::string& problem)
    : Error(path + (key.empty() ? std::string() : ": key '" + key + "'") + ": " + problem),
      path_(path),
      key_(key) {}

}  // namespace gridlight
