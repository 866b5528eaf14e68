// Test main: floating-point exceptions trap (invalid, divide-by-zero, overflow), so a NaN is
// caught where it is made, not where it is noticed.
#include <gtest/gtest.h>
#include <cfenv>

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
#ifndef SOFTCONTACT_NO_FP_TRAPS  // render tests: llvmpipe's JIT code computes with inf/NaN by design
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
#endif
  return RUN_ALL_TESTS();
}
