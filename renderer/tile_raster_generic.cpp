// The tile kernels for any x86-64 (SSE2) or other processor.
#define ROOMCAST_KERNEL_NS generic
#include "renderer/tile_raster_kernels.inc"
