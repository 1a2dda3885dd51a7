include(GoogleTest)

set(ROOMCAST_TEST_SOURCES
  renderer/image_compare_test.cpp
  renderer/image_io_test.cpp
  renderer/obj_loader_test.cpp
  renderer/rasterizer_test.cpp
  renderer/transform_test.cpp
  renderer/golden_test.cpp
  server/asset_store_test.cpp
  server/level_test.cpp
  server/scene_builder_test.cpp
  tools/render_tool_test.cpp
)

add_executable(roomcast_tests ${ROOMCAST_TEST_SOURCES} test_support.cpp)
target_include_directories(roomcast_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(roomcast_tests PRIVATE roomcast_render_tool roomcast_level roomcast_renderer PNG::PNG TBB::tbb GTest::gtest_main GTest::gmock)
target_compile_definitions(roomcast_tests PRIVATE
  ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ROOMCAST_SHARED_DIR="${ROOMCAST_SHARED_DIR}"
  ROOMCAST_RENDER_TOOL="$<TARGET_FILE:roomcast-render>")
# The subprocess test runs the built tool.
add_dependencies(roomcast_tests roomcast-render)
gtest_discover_tests(roomcast_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
