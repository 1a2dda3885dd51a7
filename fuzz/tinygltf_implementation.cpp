// tinygltf's implementation, for the fuzz targets only (see CMakeLists.txt).
// Images are decoded by the renderer's own decoders (its image callback), so
// stb_image is left out, and nothing is written.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#include <tiny_gltf.h>
