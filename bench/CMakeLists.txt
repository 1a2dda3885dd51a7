# Micro-benchmarks of the renderer's stages (Google Benchmark). See README.md.
add_executable(roomcast-bench-stages render_stages.cpp)
target_link_libraries(roomcast-bench-stages PRIVATE roomcast_level roomcast_renderer PkgConfig::TURBOJPEG benchmark::benchmark)
target_compile_definitions(roomcast-bench-stages PRIVATE
  ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ROOMCAST_SHARED_DIR="${ROOMCAST_SHARED_DIR}")

# roomcast-latency: input-to-frame latency and frames per second of a running server,
# from N WebSocket clients on this machine (Boost.Beast). See latency.md.
add_executable(roomcast-latency latency.cpp)
target_link_libraries(roomcast-latency PRIVATE Boost::headers Boost::json CLI11::CLI11 Threads::Threads)
target_compile_definitions(roomcast-latency PRIVATE ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
