// Run-time choice of the SIMD target (lol/simd.hpp).
#pragma once

#include "kernels/kernel_table.hpp"

namespace lol::detail {

// The kernels of the chosen target; chosen once per process (thread-safe).
const kernels::KernelTable& kernels() noexcept;

}  // namespace lol::detail
