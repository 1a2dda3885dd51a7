include(GoogleTest)

# Two suites: unit tests of the libraries (no server is started; the render
# tool's tests run the built tool), and end-to-end tests that start a real
# server on loopback and talk to it over real sockets. Each folder mirrors the
# source folder its tests are about.
file(GLOB ROOMCAST_UNIT_TEST_SOURCES CONFIGURE_DEPENDS
  common/*.cpp renderer/*.cpp codecs/*.cpp level/*.cpp collision/*.cpp stream/*.cpp session/*.cpp net/*.cpp tools/*.cpp
  fuzz/*.cpp docs/*.cpp)
file(GLOB ROOMCAST_E2E_TEST_SOURCES CONFIGURE_DEPENDS e2e/*.cpp fleet/*.cpp)

# What both suites share: the checkout's paths, temporary folders.
add_library(roomcast_test_support STATIC test_support.cpp)
target_include_directories(roomcast_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(roomcast_test_support PRIVATE ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

function(roomcast_test_suite name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE roomcast_test_support roomcast_server roomcast_render_tool
    PNG::PNG TBB::tbb GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    ROOMCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    ROOMCAST_RENDER_TOOL="$<TARGET_FILE:roomcast-render>"
    ROOMCAST_SERVER_BIN="$<TARGET_FILE:roomcast>")
  # The tests run the built tool and server as subprocesses.
  add_dependencies(${name} roomcast-render roomcast)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

# The fuzz targets' drivers: the regression inputs go through the same code.
roomcast_test_suite(roomcast_unit_tests ${ROOMCAST_UNIT_TEST_SOURCES} ${PROJECT_SOURCE_DIR}/fuzz/drivers.cpp)
roomcast_test_suite(roomcast_e2e_tests ${ROOMCAST_E2E_TEST_SOURCES})
# Beast's HTTP parser trips a g++ 12 maybe-uninitialized false positive under -fsanitize -O2.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(e2e/server_test_support.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
endif()
