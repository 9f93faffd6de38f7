// Picks the SIMD target once per process: the best one the CPU and the OS support, or the one
// LOL_SIMD asks for if that is not higher. xsimd 8.1's own detection is not used: it misreports
// AVX on AVX-512 machines and does not check that the OS saves the wide registers (XCR0).
#include "dispatch.hpp"

#include <cstdlib>
#include <cstring>

#include "lol/simd.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#endif

namespace lol::detail {
namespace {

enum Level { kScalar = 0, kSse2 = 1, kAvx2 = 2, kAvx512 = 3 };

#if defined(__x86_64__) || defined(__i386__)
unsigned long long read_xcr0() noexcept {
  unsigned eax = 0, edx = 0;
  __asm__ volatile("xgetbv" : "=a"(eax), "=d"(edx) : "c"(0));
  return (static_cast<unsigned long long>(edx) << 32) | eax;
}

Level cpu_level() noexcept {
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (!__get_cpuid(1, &eax, &ebx, &ecx, &edx)) return kScalar;
  if (!(edx & bit_SSE2)) return kScalar;
  const bool osxsave = (ecx & bit_OSXSAVE) != 0;
  const bool avx = (ecx & bit_AVX) != 0;
  if (!osxsave || !avx) return kSse2;
  const unsigned long long xcr0 = read_xcr0();
  const bool ymm_state = (xcr0 & 0x6) == 0x6;    // SSE and AVX state
  const bool zmm_state = (xcr0 & 0xe6) == 0xe6;  // plus opmask, ZMM0-15 upper, ZMM16-31
  if (!ymm_state) return kSse2;
  if (__get_cpuid_max(0, nullptr) < 7) return kSse2;
  __cpuid_count(7, 0, eax, ebx, ecx, edx);
  const bool avx2 = (ebx & bit_AVX2) != 0;
  const bool avx512f = (ebx & bit_AVX512F) != 0;
  if (avx512f && avx2 && zmm_state) return kAvx512;
  if (avx2) return kAvx2;
  return kSse2;
}
#else
Level cpu_level() noexcept {
  return kScalar;
}
#endif

// LOL_SIMD, or -1 when unset or unknown.
int requested_level() noexcept {
  const char* value = std::getenv("LOL_SIMD");
  if (value == nullptr) return -1;
  static const char* const names[] = {"scalar", "sse2", "avx2", "avx512"};
  for (int level = 0; level < 4; ++level) {
    if (std::strcmp(value, names[level]) == 0) return level;
  }
  return -1;
}

const kernels::KernelTable& choose() noexcept {
  int level = cpu_level();
  const int requested = requested_level();
  if (requested >= 0 && requested < level) level = requested;
  switch (level) {
    case kAvx512:
      return kernels::avx512_table();
    case kAvx2:
      return kernels::avx2_table();
    case kSse2:
      return kernels::sse2_table();
    default:
      return kernels::scalar_table();
  }
}

}  // namespace

const kernels::KernelTable& kernels() noexcept {
  static const kernels::KernelTable& table = choose();
  return table;
}

}  // namespace lol::detail

namespace lol {
const char* simd_target() noexcept {
  return detail::kernels().name;
}
}  // namespace lol
