// The kernels for AVX2 (this file alone is built with -mavx2).
#define LOL_TARGET_NS avx2
#define LOL_TARGET_NAME "avx2"
#define LOL_TARGET_TABLE avx2_table
#define LOL_TARGET_ARCH xsimd::avx2
// Code written for 8-float vectors alone (the seeds' lists in dilate_kernels.inl).
#define LOL_TARGET_AVX2 1
#include "kernels/target_impl.inl"
