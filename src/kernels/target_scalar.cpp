// The kernels as plain scalar code: the reference every SIMD target is tested against.
#define LOL_TARGET_NS scalar
#define LOL_TARGET_NAME "scalar"
#define LOL_TARGET_TABLE scalar_table
#include "kernels/target_impl.inl"
