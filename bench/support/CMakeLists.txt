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
roomcast_include_root(roomcast_bench_support bench/support)
target_link_libraries(roomcast_bench_support
  PUBLIC roomcast_session Boost::headers Boost::json CLI11::CLI11 Threads::Threads)
target_compile_definitions(roomcast_bench_support PRIVATE ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
