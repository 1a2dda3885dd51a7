# roomcast-bench-collision: the collision world's build, update and per-walker
# tick costs on the default level and on levels of over a million triangles.
add_executable(roomcast-bench-collision collision_bench.cpp collision_levels.cpp)
roomcast_include_root(roomcast-bench-collision bench/collision)
target_link_libraries(roomcast-bench-collision PRIVATE roomcast_level roomcast_collision)
target_compile_definitions(roomcast-bench-collision PRIVATE ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# roomcast-bench-embree: Bullet against Embree on what both do (building a
# level, casting rays), the figures behind the collision library's choice.
# Only where libembree-dev is installed: the project does not depend on it.
find_package(embree 3 QUIET)
if(embree_FOUND)
  add_executable(roomcast-bench-embree collision_embree.cpp collision_levels.cpp)
  roomcast_include_root(roomcast-bench-embree bench/collision)
  target_link_libraries(roomcast-bench-embree PRIVATE roomcast_level roomcast_collision embree)
  target_compile_definitions(roomcast-bench-embree PRIVATE ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
