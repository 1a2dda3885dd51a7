# roomcast-soak: walkers and editors in one session for a minute, with the server's
# memory, errors, the op stream every client saw, and frames per second. See soak.md.
add_executable(roomcast-soak
  soak.cpp soak_client.cpp soak_edits.cpp soak_level.cpp soak_report.cpp soak_run.cpp)
roomcast_include_root(roomcast-soak bench/soak)
target_link_libraries(roomcast-soak PRIVATE roomcast_bench_support)

# roomcast-soak for a second against a server it starts: it fails the suite when an
# invariant of the op stream, the errors or the server breaks. No figure is checked.
if(ROOMCAST_BUILD_TESTS)
  add_test(NAME bench.soak COMMAND roomcast-soak --server $<TARGET_FILE:roomcast> --size 320x180 --seconds 1
           --walkers 2 --editors 1 --server-log ${CMAKE_CURRENT_BINARY_DIR}/soak-test.log)
  set_tests_properties(bench.soak PROPERTIES TIMEOUT 60 LABELS bench)
endif()
