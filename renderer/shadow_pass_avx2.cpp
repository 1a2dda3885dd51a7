// The shading pass's lanes for processors with AVX2 (chosen at run time).
#define ROOMCAST_KERNEL_NS avx2
#include "renderer/shadow_pass_kernels.inc"
