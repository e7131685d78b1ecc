#include "gridlight/calibration/procam_folder.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <sstream>

#include "gridlight/core/error.hpp"

namespace gridlight {
namespace {

namespace fs = std::filesystem;

int read_int(const cv::FileNode& node, const std::string& path, const std::string& key) {
  if (!node.isInt() && !node.isReal()) throw FileError(path, key, "expected a number");
  return static_cast<int>(node.real());
}

}  // namespace

ProcamFolderInfo read_procam_folder_info(const std::string& dir) {
  const std::string path = (fs::path(dir) / "calib-info.yml").string();
  if (!fs::exists(path)) throw FileError(path, "", "file not found");
  cv::FileStorage file;
  try {
    file.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw FileError(path, "", std::string("not a readable YAML file: ") + e.what());
  }
  if (!file.isOpened()) throw FileError(path, "", "cannot be opened");
  ProcamFolderInfo info;
  const cv::FileNode root = file.root();
  if (!root["camW"].empty() && !root["camH"].empty()) {
    info.camera_size = {read_int(root["camW"], path, "camW"), read_int(root["camH"], path, "camH")};
  }
  if (!root["prjW"].empty() && !root["prjH"].empty()) {
    info.projector_size = {read_int(root["prjW"], path, "prjW"), read_int(root["prjH"], path, "prjH")};
  }
  const cv::FileNode board = root["boardSize"];
  if (board.empty()) throw FileError(path, "boardSize", "missing");
  if (!board.isSeq() || board.size() != 2) throw FileError(path, "boardSize", "expected [squares x, squares y]");
  info.board.squares = {read_int(board[0], path, "boardSize"), read_int(board[1], path, "boardSize")};
  if (root["sqSize"].empty()) throw FileError(path, "sqSize", "missing");
  if (!root["sqSize"].isInt() && !root["sqSize"].isReal()) throw FileError(path, "sqSize", "expected a number");
  info.board.square_size = root["sqSize"].real();
  try {
    info.board.check();
  } catch (const InvalidArgument& e) {
    throw FileError(path, "boardSize/sqSize", e.what());
  }
  const cv::FileNode sets = root["sets"];
  if (!sets.empty()) {
    if (!sets.isSeq()) throw FileError(path, "sets", "expected a list of view numbers");
    for (const cv::FileNode& s : sets) info.sets.push_back(read_int(s, path, "sets"));
  }
  return info;
}

std::string procam_image_path(const std::string& dir, const char* kind, int id) {
  char name[64];
  std::snprintf(name, sizeof(name), "%s%02d.png", kind, id);
  return (fs::path(dir) / name).string();
}

std::vector<ProcamViewImages> load_procam_views(const std::string& dir, const std::vector<int>& ids) {
  std::vector<ProcamViewImages> views;
  for (int id : ids) {
    ProcamViewImages v;
    v.id = id;
    auto load = [&](const char* kind, cv::Mat& image) {
      const std::string path = procam_image_path(dir, kind, id);
      if (!fs::exists(path)) {
        if (v.missing.empty()) v.missing = fs::path(path).filename().string() + " not found";
        return;
      }
      image = cv::imread(path, cv::IMREAD_COLOR);
      if (image.empty() && v.missing.empty()) v.missing = fs::path(path).filename().string() + " cannot be read as an image";
    };
    load("lightGrid", v.white);
    load("colorGrid", v.grid);
    views.push_back(std::move(v));
  }
  return views;
}

std::vector<int> parse_view_list(const std::string& text) {
  std::vector<int> ids;
  std::stringstream ss(text);
  std::string item;
  auto number = [&](const std::string& s) {
    size_t used = 0;
    int v = -1;
    try {
      v = std::stoi(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size() || v < 0) throw InvalidArgument("views: '" + s + "' is not a view number (use e.g. 1-8 or 1,3,5)");
    return v;
  };
  while (std::getline(ss, item, ',')) {
    if (item.empty()) throw InvalidArgument("views: empty entry in '" + text + "'");
    const size_t dash = item.find('-');
    if (dash == std::string::npos) {
      ids.push_back(number(item));
      continue;
    }
    const int a = number(item.substr(0, dash)), b = number(item.substr(dash + 1));
    if (b < a) throw InvalidArgument("views: range '" + item + "' runs backwards");
    for (int k = a; k <= b; ++k) ids.push_back(k);
  }
  if (ids.empty()) throw InvalidArgument("views: no view numbers in '" + text + "'");
  return ids;
}

}  // namespace gridlight
