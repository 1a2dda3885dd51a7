// The vertex kernels for any x86-64 (SSE2) or other processor.
#define ROOMCAST_KERNEL_NS generic
#include "renderer/vertex_kernels.inc"
