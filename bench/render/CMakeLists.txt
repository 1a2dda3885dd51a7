# Micro-benchmarks of the renderer's stages (Google Benchmark). See ../README.md.
# The renderer benchmark proper (render.sh, sweep.py, classic.py) times
# tools/roomcast-render and needs nothing built here.
add_executable(roomcast-bench-stages render_stages.cpp)
target_link_libraries(roomcast-bench-stages PRIVATE roomcast_level roomcast_codecs PkgConfig::TURBOJPEG benchmark::benchmark)
target_compile_definitions(roomcast-bench-stages PRIVATE ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
