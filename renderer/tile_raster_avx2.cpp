// The tile kernels for processors with AVX2 (chosen at run time).
#define ROOMCAST_KERNEL_NS avx2
#include "renderer/tile_raster_kernels.inc"
