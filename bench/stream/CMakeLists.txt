# roomcast-bench-encode: OpenH264, libvpx VP8 and JPEG on frames of the default level
# along the scripted walk: encode time on one thread, size, SSIM. See ../README.md.
add_executable(roomcast-bench-encode encode.cpp walk_path.cpp)
roomcast_include_root(roomcast-bench-encode bench/stream)
target_link_libraries(roomcast-bench-encode PRIVATE roomcast_bench_support roomcast_level roomcast_codecs)
target_compile_definitions(roomcast-bench-encode PRIVATE ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# What TLS costs per 720p frame: OpenSSL encrypting a frame's bytes with the
# server's own context. See docs/performance.md "TLS".
add_executable(roomcast-bench-tls tls_frame.cpp)
target_link_libraries(roomcast-bench-tls PRIVATE roomcast_net benchmark::benchmark)
