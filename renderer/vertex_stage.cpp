#include "renderer/vertex_stage.hpp"

#include "renderer/tile_raster.hpp"

namespace roomcast::render::detail {

namespace avx2 {
void transform_vertices(const vertex_job& job, std::size_t begin, std::size_t end);
}
namespace generic {
void transform_vertices(const vertex_job& job, std::size_t begin, std::size_t end);
}

void transform_vertices(const vertex_job& job, std::size_t begin, std::size_t end) {
  if (active_simd() == simd_level::avx2)
    avx2::transform_vertices(job, begin, end);
  else
    generic::transform_vertices(job, begin, end);
}

}  // namespace roomcast::render::detail
