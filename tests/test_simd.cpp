// The run-time dispatch: LOL_SIMD picks the target (capped at what the CPU has), and
// lol::simd_target() names it. ctest runs the whole suite once per target (tests/CMakeLists.txt).
#include <gtest/gtest.h>

#include <lol/lol.h>
#include <lol/simd.hpp>

#include <cstdlib>
#include <string>

namespace {

int rank(const std::string& name) {
  const char* order[] = {"scalar", "sse2", "avx2", "avx512"};
  for (int k = 0; k < 4; ++k) {
    if (name == order[k]) return k;
  }
  return -1;
}

TEST(Simd, TargetIsKnownAndAgreesWithTheCAbi) {
  const std::string target = lol::simd_target();
  EXPECT_GE(rank(target), 0) << target;
  EXPECT_EQ(target, lol_simd_target());
}

TEST(Simd, RequestedTargetIsHonouredOrCapped) {
  const char* requested = std::getenv("LOL_SIMD");
  if (requested == nullptr || rank(requested) < 0) GTEST_SKIP() << "LOL_SIMD not set";
  const std::string target = lol::simd_target();
  EXPECT_LE(rank(target), rank(requested)) << "never above the request";
  if (target != requested) {
    GTEST_SKIP() << "this CPU lacks " << requested << "; the suite ran on " << target;
  }
}

}  // namespace
