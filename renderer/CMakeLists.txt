# The renderer: maths, meshes, OBJ/MTL and glTF, images (decoding textures), the
# rasterizer: pixels only. No sockets, no JSON, no encoders (codecs/).
add_library(roomcast_renderer STATIC
  avatar.cpp
  clipper.cpp
  image_compare.cpp
  gltf_loader.cpp
  gltf_mesh.cpp
  image_io.cpp
  material_textures.cpp
  mesh.cpp
  obj_loader.cpp
  handles.cpp
  outline.cpp
  rasterizer.cpp
  shadow_maps.cpp
  shadow_pass.cpp
  shadow_pass_avx2.cpp
  shadow_pass_generic.cpp
  sprite_setup.cpp
  texture.cpp
  tile_raster.cpp
  tile_raster_avx2.cpp
  tile_raster_generic.cpp
  transform.cpp
  vertex_avx2.cpp
  vertex_generic.cpp
  vertex_stage.cpp
)
roomcast_include_root(roomcast_renderer renderer)
target_link_libraries(roomcast_renderer
  PUBLIC roomcast_common glm::glm
  PRIVATE TBB::tbb PNG::PNG PkgConfig::TURBOJPEG tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF Threads::Threads)
# glm's experimental extensions (quaternions, matrix decompositions) are used.
target_compile_definitions(roomcast_renderer PUBLIC GLM_ENABLE_EXPERIMENTAL)
# The AVX2 kernels; no FMA contraction, so both kernel sets give the same pixels.
# errno is never read after maths calls, so sqrt may use vector instructions.
set_source_files_properties(tile_raster_avx2.cpp vertex_avx2.cpp shadow_pass_avx2.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx2;-ffp-contract=off;-fno-math-errno")
set_source_files_properties(tile_raster_generic.cpp vertex_generic.cpp shadow_pass_generic.cpp PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno")
