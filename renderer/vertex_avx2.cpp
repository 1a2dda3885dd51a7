// The vertex kernels for processors with AVX2 (chosen at run time).
#define ROOMCAST_KERNEL_NS avx2
#include "renderer/vertex_kernels.inc"
