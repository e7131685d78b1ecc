#include <gtest/gtest.h>

#include "gridlight/core/error.hpp"
#include "gridlight/core/stage_timer.hpp"

namespace gridlight {
namespace {

TEST(FileError, MessageNamesFileKeyAndProblem) {
  const FileError e("rig.yml", "camK", "expected a 3x3 matrix, got 2x3");
  EXPECT_EQ(std::string(e.what()), "rig.yml: key 'camK': expected a 3x3 matrix, got 2x3");
  EXPECT_EQ(e.path(), "rig.yml");
  EXPECT_EQ(e.key(), "camK");
}

TEST(FileError, WithoutKeyNamesFileAndProblem) {
  const FileError e("rig.yml", "", "file is empty");
  EXPECT_EQ(std::string(e.what()), "rig.yml: file is empty");
}

TEST(StageTimings, SumsRepeatedStagesAndTotals) {
  StageTimings t;
  t.add("decode", 2.0);
  t.add("triangulate", 1.5);
  t.add("decode", 0.5);
  EXPECT_DOUBLE_EQ(t.get("decode"), 2.5);
  EXPECT_DOUBLE_EQ(t.get("missing"), 0.0);
  EXPECT_DOUBLE_EQ(t.total(), 4.0);
  EXPECT_EQ(t.summary(), "decode 2.00 ms, triangulate 1.50 ms, decode 0.50 ms");
}

}  // namespace
}  // namespace gridlight
