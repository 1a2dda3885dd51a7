// tinyobjloader's implementation, for the fuzz targets only (see CMakeLists.txt).
#define TINYOBJLOADER_IMPLEMENTATION
#include <tiny_obj_loader.h>
