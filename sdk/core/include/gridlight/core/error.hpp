#pragma once
// Typed exceptions thrown inside the C++ core. The C ABI catches them and turns each kind into a
// status code, so every kind here maps to exactly one code there.

#include <stdexcept>
#include <string>

namespace gridlight {

// Base of every error Gridlight throws on purpose.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// A caller passed something unusable: NULL, wrong size or type, out-of-range option.
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

// A file could not be read or written, or its content is not what the format says.
// The message names the file, the key and the problem.
class FileError : public Error {
 public:
  FileError(const std::string& path, const std::string& key, const std::string& problem);
  const std::string& path() const { return path_; }
  const std::string& key() const { return key_; }

 private:
  std::string path_;
  std::string key_;
};

// A call came in a state where it cannot run (e.g. tracking before a scan).
class InvalidState : public Error {
 public:
  using Error::Error;
};

// A stage that is specified but not built yet. Thrown instead of producing placeholder output.
class NotImplemented : public Error {
 public:
  using Error::Error;
};

}  // namespace gridlight
