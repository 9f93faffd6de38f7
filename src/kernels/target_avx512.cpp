// The kernels for AVX-512F (this file alone is built with -mavx512f).
#define LOL_TARGET_NS avx512
#define LOL_TARGET_NAME "avx512"
#define LOL_TARGET_TABLE avx512_table
#define LOL_TARGET_ARCH xsimd::avx512f
#include "kernels/target_impl.inl"
