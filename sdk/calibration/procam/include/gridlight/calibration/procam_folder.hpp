#pragma once
// A calibration capture folder laid out like shared/data/procam/rig-a:
//   calib-info.yml            camW, camH, prjW, prjH, boardSize [squares x, squares y], sqSize, sets
//   lightGridNN.png           white-light image of board pose NN (two digits, 01..)
//   colorGridNN.png           colour-grid image of the same pose

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "gridlight/calibration/procam_calibration.hpp"

namespace gridlight {

struct ProcamFolderInfo {
  cv::Size camera_size;     // camW x camH (0x0 when absent)
  cv::Size projector_size;  // prjW x prjH (0x0 when absent)
  BoardSpec board;          // boardSize and sqSize
  std::vector<int> sets;    // view numbers listed in the file (empty when absent)
};

// Reads DIR/calib-info.yml. Throws FileError naming the file and key when it is missing or a
// value is malformed; boardSize and sqSize are required, the rest optional.
ProcamFolderInfo read_procam_folder_info(const std::string& dir);

// DIR/lightGridNN.png or DIR/colorGridNN.png.
std::string procam_image_path(const std::string& dir, const char* kind, int id);

// Loads the two images of each listed view. A missing or unreadable image does not throw: the
// view comes back with that image empty and `missing` saying which file and why, so the
// calibration skips it with the reason.
std::vector<ProcamViewImages> load_procam_views(const std::string& dir, const std::vector<int>& ids);

// Parses a view list: "1-8", "1,3,5", "1-4,7" -> {1, 2, 3, 4, 7}. Throws InvalidArgument.
std::vector<int> parse_view_list(const std::string& text);

}  // namespace gridlight
