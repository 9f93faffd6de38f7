// Run-time SIMD dispatch: which instruction set the kernels use.
#pragma once

#include "lol/export.h"

namespace lol {

// "scalar", "sse2", "avx2" or "avx512": the best target the CPU and OS support, or the one the
// environment variable LOL_SIMD asks for, capped at what the CPU supports (an unknown value is
// ignored). Chosen once, on first use, for the whole process.
LOL_API const char* simd_target() noexcept;

}  // namespace lol
