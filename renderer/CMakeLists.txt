# The renderer: maths, meshes, OBJ/MTL, images, the rasterizer. No sockets, no JSON.
add_library(roomcast_renderer STATIC
  image_compare.cpp
  image_io.cpp
  mesh.cpp
  obj_loader.cpp
  rasterizer.cpp
  transform.cpp
)
target_include_directories(roomcast_renderer PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(roomcast_renderer
  PUBLIC glm::glm
  PRIVATE TBB::tbb PNG::PNG PkgConfig::TURBOJPEG tinyobjloader::tinyobjloader Threads::Threads)
# glm's experimental extensions (quaternions, matrix decompositions) are used.
target_compile_definitions(roomcast_renderer PUBLIC GLM_ENABLE_EXPERIMENTAL GLM_FORCE_XYZW_ONLY)
