#include <gtest/gtest.h>

#include "harness/view.hpp"

namespace drc {
namespace {

TEST(IntMath, FloorCeilModForNegatives) {
  EXPECT_EQ(floor_div(-7, 2), -4);
  EXPECT_EQ(floor_div(7, 2), 3);
  EXPECT_EQ(floor_div(-6, 2), -3);
  EXPECT_EQ(ceil_div(-7, 2), -3);
  EXPECT_EQ(ceil_div(7, 2), 4);
  EXPECT_EQ(floor_mod(-7, 3), 2);
  EXPECT_EQ(floor_mod(7, 3), 1);
}

TEST(View, RefusesZeroDirection) { EXPECT_THROW(View({4, 4, 4}, {0, 0, 0}), std::invalid_argument); }

}  // namespace
}  // namespace drc
