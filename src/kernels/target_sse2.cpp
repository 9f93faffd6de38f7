// The kernels for SSE2 (the x86-64 baseline: built with the library's own flags).
#define LOL_TARGET_NS sse2
#define LOL_TARGET_NAME "sse2"
#define LOL_TARGET_TABLE sse2_table
#define LOL_TARGET_ARCH xsimd::sse2
#include "kernels/target_impl.inl"
