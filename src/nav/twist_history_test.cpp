#include "explore/nav/twist_history.hpp"

#include <gtest/gtest.h>

namespace explore::nav {
namespace {

Twist2 Vx(double vx) { return Twist2{vx, 0.0, 0.0}; }

TEST(TwistHistory, EmptyHasNothing) {
  const TwistHistory h(4);
  EXPECT_FALSE(h.Latest());
  EXPECT_FALSE(h.At(1.0));
  EXPECT_FALSE(h.newest_stamp_s());
}

TEST(TwistHistory, AtIsTheNewestSampleNotAfterTheStamp) {
  TwistHistory h(8);
  h.Add(1.000, Vx(0.1));
  h.Add(1.025, Vx(0.2));
  h.Add(1.050, Vx(0.3));
  EXPECT_DOUBLE_EQ(h.At(1.025)->vx, 0.2);  // exactly at a sample
  EXPECT_DOUBLE_EQ(h.At(1.040)->vx, 0.2);  // between: the one before
  EXPECT_DOUBLE_EQ(h.At(2.000)->vx, 0.3);  // after all: the newest
  EXPECT_DOUBLE_EQ(h.At(0.500)->vx, 0.1);  // before all: the oldest there is
  EXPECT_DOUBLE_EQ(h.Latest()->vx, 0.3);
  EXPECT_DOUBLE_EQ(*h.newest_stamp_s(), 1.050);
}

TEST(TwistHistory, KeepsOnlyTheLastCapacitySamples) {
  TwistHistory h(2);
  h.Add(1.0, Vx(0.1));
  h.Add(2.0, Vx(0.2));
  h.Add(3.0, Vx(0.3));
  EXPECT_DOUBLE_EQ(h.At(1.0)->vx, 0.2);  // 1.0 fell out: the oldest left
}

TEST(TwistHistory, ARepeatedStampKeepsBothAndAnswersTheNewer) {
  TwistHistory h(8);
  h.Add(5.0, Vx(0.1));
  h.Add(5.0, Vx(0.2));  // a reset publishes the same stamp again
  EXPECT_DOUBLE_EQ(h.At(5.0)->vx, 0.2);
  EXPECT_DOUBLE_EQ(*h.newest_stamp_s(), 5.0);
}

TEST(TwistHistory, TimeGoingBackStartsAfresh) {
  TwistHistory h(8);
  h.Add(10.0, Vx(0.1));
  h.Add(11.0, Vx(0.2));
  h.Add(0.5, Vx(0.7));  // the clock restarted
  EXPECT_DOUBLE_EQ(*h.newest_stamp_s(), 0.5);
  EXPECT_DOUBLE_EQ(h.At(11.0)->vx, 0.7);
  EXPECT_DOUBLE_EQ(h.At(0.1)->vx, 0.7);
}

}  // namespace
}  // namespace explore::nav
