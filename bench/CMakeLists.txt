# Micro-benchmarks of the renderer's stages (Google Benchmark). See README.md.
add_executable(roomcast-bench-stages render_stages.cpp)
target_link_libraries(roomcast-bench-stages PRIVATE roomcast_level roomcast_codecs PkgConfig::TURBOJPEG benchmark::benchmark)
target_compile_definitions(roomcast-bench-stages PRIVATE ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# What TLS costs per 720p frame: OpenSSL encrypting a frame's bytes with the
# server's own context. See docs/performance.md "TLS".
add_executable(roomcast-bench-tls tls_frame.cpp)
target_link_libraries(roomcast-bench-tls PRIVATE roomcast_net benchmark::benchmark)

# What the WebSocket load tools share: the started server and its options, the
# WebSocket client and its frame checks (with the server's own frame header, hence
# roomcast_session), /proc.
add_library(roomcast_bench_support STATIC
  bench_support.cpp
  frame_checks.cpp
  server_process.cpp
  tool_options.cpp
  ws_client.cpp
)
roomcast_include_root(roomcast_bench_support bench)
target_link_libraries(roomcast_bench_support
  PUBLIC roomcast_session Boost::headers Boost::json CLI11::CLI11 Threads::Threads)
target_compile_definitions(roomcast_bench_support PRIVATE ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# roomcast-latency: input-to-frame latency and frames per second of a running server,
# from N WebSocket clients on this machine (Boost.Beast), and with --ssim the
# received frames against a render of the level in process. See latency.md.
add_executable(roomcast-latency latency.cpp latency_client.cpp latency_run.cpp frame_quality.cpp)
target_link_libraries(roomcast-latency PRIVATE roomcast_bench_support roomcast_level)

# roomcast-soak: walkers and editors in one session for a minute, with the server's
# memory, errors, the op stream every client saw, and frames per second. See soak.md.
add_executable(roomcast-soak
  soak.cpp soak_client.cpp soak_edits.cpp soak_level.cpp soak_report.cpp soak_run.cpp)
target_link_libraries(roomcast-soak PRIVATE roomcast_bench_support)

# Each tool for a second or two against a server it starts, so that a change that
# breaks a tool, or the protocol its clients check, fails the suite. No figure is
# checked: roomcast-latency fails only when it measured nothing, roomcast-soak when
# an invariant of the op stream, the errors or the server breaks.
if(ROOMCAST_BUILD_TESTS)
  set(quick --server $<TARGET_FILE:roomcast> --size 320x180 --seconds 1)
  add_test(NAME bench.latency COMMAND roomcast-latency ${quick} --clients 1 --warmup 0 --ssim 4
           --server-log ${CMAKE_CURRENT_BINARY_DIR}/latency-test.log)
  add_test(NAME bench.latency_edit COMMAND roomcast-latency ${quick} --scenario edit --viewers 1 --warmup 0
           --server-log ${CMAKE_CURRENT_BINARY_DIR}/latency-edit-test.log)
  add_test(NAME bench.soak COMMAND roomcast-soak ${quick} --walkers 2 --editors 1
           --server-log ${CMAKE_CURRENT_BINARY_DIR}/soak-test.log)
  set_tests_properties(bench.latency bench.latency_edit bench.soak PROPERTIES TIMEOUT 60 LABELS bench)
endif()

# roomcast-bench-encode: OpenH264, libvpx VP8 and JPEG on frames of the default level
# along the scripted walk: encode time on one thread, size, SSIM. See README.md.
add_executable(roomcast-bench-encode encode.cpp walk_path.cpp)
target_link_libraries(roomcast-bench-encode PRIVATE roomcast_bench_support roomcast_level)
target_compile_definitions(roomcast-bench-encode PRIVATE ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# roomcast-link: a TCP proxy adding one-way delay and a rate limit per direction,
# for measuring the stream over a slower, longer link. See README.md.
add_executable(roomcast-link link_proxy.cpp)
target_link_libraries(roomcast-link PRIVATE roomcast_bench_support)

# roomcast-bench-collision: the collision world's build, update and per-walker
# tick costs on the default level and on levels of over a million triangles.
add_executable(roomcast-bench-collision collision_bench.cpp collision_levels.cpp)
target_link_libraries(roomcast-bench-collision PRIVATE roomcast_level roomcast_collision)
target_compile_definitions(roomcast-bench-collision PRIVATE ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# roomcast-bench-embree: Bullet against Embree on what both do (building a
# level, casting rays), the figures behind the collision library's choice.
# Only where libembree-dev is installed: the project does not depend on it.
find_package(embree 3 QUIET)
if(embree_FOUND)
  add_executable(roomcast-bench-embree collision_embree.cpp collision_levels.cpp)
  target_link_libraries(roomcast-bench-embree PRIVATE roomcast_level roomcast_collision embree)
  target_compile_definitions(roomcast-bench-embree PRIVATE ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
