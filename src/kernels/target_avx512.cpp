// The kernels for AVX-512F (this file alone is built with -mavx512f).
#define LOL_TARGET_NS avx512
#define LOL_TARGET_NAME "avx512"
#define LOL_TARGET_TABLE avx512_table
#define LOL_TARGET_ARCH xsimd::avx512f
// Code written for 16-float vectors alone (edges_kernels.inl): this target, whatever the
// compiler's flags (a -march=native build gives the other targets __AVX512F__ too).
#define LOL_TARGET_AVX512 1
#include "kernels/target_impl.inl"
