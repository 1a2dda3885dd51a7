include(GoogleTest)

set(ROOMCAST_TEST_SOURCES
  renderer/image_compare_test.cpp
  renderer/image_io_test.cpp
  renderer/obj_loader_test.cpp
  renderer/outline_test.cpp
  renderer/rasterizer_test.cpp
  renderer/transform_test.cpp
  renderer/golden_test.cpp
  server/asset_store_test.cpp
  server/level_test.cpp
  server/scene_builder_test.cpp
  server/camera_rig_test.cpp
  server/child_server.cpp
  server/edit_ops_test.cpp
  server/edit_test.cpp
  server/frame_header_test.cpp
  server/api_test.cpp
  server/http_test.cpp
  server/journal_test.cpp
  server/limits_test.cpp
  server/metrics_test.cpp
  server/origin_test.cpp
  server/path_escape_test.cpp
  server/protocol_test.cpp
  server/render_pool_test.cpp
  server/server_test.cpp
  server/session_test.cpp
  server/server_test_support.cpp
  server/sprite_motion_test.cpp
  server/tokens_test.cpp
  tools/render_tool_test.cpp
  fuzz/regression_test.cpp
  # The fuzz targets' drivers: the regression inputs go through the same code.
  ${PROJECT_SOURCE_DIR}/fuzz/drivers.cpp
)

add_executable(roomcast_tests ${ROOMCAST_TEST_SOURCES} test_support.cpp)
target_include_directories(roomcast_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(roomcast_tests PRIVATE roomcast_server roomcast_render_tool roomcast_level roomcast_renderer PNG::PNG TBB::tbb GTest::gtest_main GTest::gmock)
target_compile_definitions(roomcast_tests PRIVATE
  ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ROOMCAST_SHARED_DIR="${ROOMCAST_SHARED_DIR}"
  ROOMCAST_RENDER_TOOL="$<TARGET_FILE:roomcast-render>"
  ROOMCAST_SERVER_BIN="$<TARGET_FILE:roomcast>")
# Beast's HTTP parser trips a g++ 12 maybe-uninitialized false positive under -fsanitize -O2.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(server/server_test_support.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
endif()
# The subprocess test runs the built tool.
add_dependencies(roomcast_tests roomcast-render roomcast)
gtest_discover_tests(roomcast_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
