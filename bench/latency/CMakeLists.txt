# roomcast-latency: input-to-frame latency and frames per second of a running server,
# from N WebSocket clients on this machine (Boost.Beast), and with --ssim the
# received frames against a render of the level in process. See latency.md.
add_executable(roomcast-latency latency.cpp latency_client.cpp latency_run.cpp frame_quality.cpp)
roomcast_include_root(roomcast-latency bench/latency)
target_link_libraries(roomcast-latency PRIVATE roomcast_bench_support roomcast_level roomcast_codecs)

# roomcast-link: a TCP proxy adding one-way delay and a rate limit per direction,
# for measuring the stream over a slower, longer link. See ../README.md.
add_executable(roomcast-link link_proxy.cpp)
target_link_libraries(roomcast-link PRIVATE roomcast_bench_support)

# roomcast-latency for a second or two against a server it starts, so that a change
# that breaks it, or the protocol its clients check, fails the suite. No figure is
# checked: it fails only when it measured nothing.
if(ROOMCAST_BUILD_TESTS)
  set(quick --server $<TARGET_FILE:roomcast> --size 320x180 --seconds 1)
  add_test(NAME bench.latency COMMAND roomcast-latency ${quick} --clients 1 --warmup 0 --ssim 4
           --server-log ${CMAKE_CURRENT_BINARY_DIR}/latency-test.log)
  add_test(NAME bench.latency_edit COMMAND roomcast-latency ${quick} --scenario edit --viewers 1 --warmup 0
           --server-log ${CMAKE_CURRENT_BINARY_DIR}/latency-edit-test.log)
  set_tests_properties(bench.latency bench.latency_edit PROPERTIES TIMEOUT 60 LABELS bench)
endif()
