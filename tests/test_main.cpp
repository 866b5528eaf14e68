// Test main: floating-point exceptions trap (invalid, divide-by-zero, overflow), so a NaN is
// caught where it is made, not where it is noticed.
#include <cfenv>
#include <gtest/gtest.h>

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  return RUN_ALL_TESTS();
}
