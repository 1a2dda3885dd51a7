// The shading pass's lanes for any processor.
#define ROOMCAST_KERNEL_NS generic
#include "renderer/shadow_pass_kernels.inc"
