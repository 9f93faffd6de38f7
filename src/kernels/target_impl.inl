// The body of every src/kernels/target_*.cpp: the kernels compiled for one SIMD target and its
// KernelTable. The including file defines
//   LOL_TARGET_NS     a namespace of its own (per-target code never shares a symbol)
//   LOL_TARGET_NAME   the name lol_simd_target() reports
//   LOL_TARGET_TABLE  the table's accessor, declared in kernel_table.hpp
//   LOL_TARGET_ARCH   the xsimd architecture (absent for the scalar target)
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "kernels/kernel_table.hpp"

#ifdef LOL_TARGET_ARCH
#include <immintrin.h>

#include <xsimd/xsimd.hpp>
#endif

namespace lol::kernels {
namespace LOL_TARGET_NS {
namespace {

#include "kernels/ops.inl"

#include "kernels/transpose.inl"

#include "kernels/dilate_kernels.inl"
#include "kernels/distance_kernels.inl"
#include "kernels/edges_kernels.inl"
#include "kernels/finite_kernels.inl"
#include "kernels/loss_kernels.inl"

}  // namespace
}  // namespace LOL_TARGET_NS

const KernelTable& LOL_TARGET_TABLE() noexcept {
  static const KernelTable table{
      LOL_TARGET_NAME,
      &LOL_TARGET_NS::edges_plane,
      &LOL_TARGET_NS::edges_backward_plane,
      &LOL_TARGET_NS::dilate_plane,
      &LOL_TARGET_NS::dilate_backward_plane,
      &LOL_TARGET_NS::loss_terms_plane,
      &LOL_TARGET_NS::chessboard_distance_plane,
      &LOL_TARGET_NS::max_distance_plane,
      &LOL_TARGET_NS::all_magnitudes_below,
  };
  return table;
}

}  // namespace lol::kernels
