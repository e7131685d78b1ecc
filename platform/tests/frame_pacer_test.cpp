// Pacing at the recorded speed. No durations are measured: a frame due 10 s later cannot arrive
// within 1 ms, and one due now arrives at once.

#include <gtest/gtest.h>

#include "gridlight/platform/frame_pacer.hpp"
#include "gridlight/platform/virtual_rig_source.hpp"
#include "platform_test_support.hpp"

namespace gridlight::testing {
namespace {

using std::chrono::milliseconds;

TEST(FramePacer, AsFastAsPossibleNeverWaits) {
  FramePacer pacer(Pacing::kAsFastAsPossible);
  EXPECT_TRUE(pacer.wait_until_due(0.0, milliseconds(0)));
  EXPECT_TRUE(pacer.wait_until_due(1e6, milliseconds(0)));
}

TEST(FramePacer, RecordedPaceHoldsBackFramesThatAreNotDue) {
  FramePacer pacer(Pacing::kRecorded);
  EXPECT_TRUE(pacer.wait_until_due(5.0, milliseconds(0)));    // the first frame is due at once
  EXPECT_FALSE(pacer.wait_until_due(15.0, milliseconds(1)));  // 10 s later
  EXPECT_TRUE(pacer.wait_until_due(5.0, milliseconds(0)));    // not later than the first
  pacer.restart();
  EXPECT_TRUE(pacer.wait_until_due(15.0, milliseconds(0)));   // a resumed stream starts at once
}

TEST(FramePacer, SourcesPaceAndResume) {
  std::vector<sim::TimedPose> trajectory(2);
  trajectory[0].timestamp = 0.0;
  trajectory[1].timestamp = 10.0;
  VirtualRigSource source(small_virtual_rig(), trajectory, Pacing::kRecorded);
  source.open();
  source.start();
  Frame frame;
  ASSERT_EQ(source.next(frame, milliseconds(0)), FrameStatus::kFrame);
  EXPECT_EQ(source.next(frame, milliseconds(1)), FrameStatus::kTimeout);
  source.stop();
  source.start();
  ASSERT_EQ(source.next(frame, milliseconds(0)), FrameStatus::kFrame);
  EXPECT_EQ(frame.sequence, 1u);
}

}  // namespace
}  // namespace gridlight::testing
