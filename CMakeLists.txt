cmake_minimum_required(VERSION 3.25)
project(roomcast VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ROOMCAST_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ROOMCAST_TSAN "Build with ThreadSanitizer" OFF)
option(ROOMCAST_WERROR "Treat warnings as errors" ON)
option(ROOMCAST_BUILD_TESTS "Build the tests" ON)
option(ROOMCAST_BUILD_BENCH "Build the micro-benchmarks" ON)
option(ROOMCAST_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; see docs/fuzzing.md)" OFF)

add_compile_options(-Wall -Wextra)
# g++ 12 reports std::string appends at -O3 as overlapping memcpy calls (GCC
# bug 105329, a false positive inside libstdc++); the check is off for that.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()
if(ROOMCAST_WERROR)
  add_compile_options(-Werror)
endif()
if(ROOMCAST_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# ThreadSanitizer cannot be combined with AddressSanitizer. g++ warns
# (-Wtsan) that TSan does not model Asio's std::atomic_thread_fence in its
# handler completion; the hand-off of handlers between threads is ordered by
# the scheduler's mutex, which TSan does see, so the warning is off.
if(ROOMCAST_TSAN)
  if(ROOMCAST_SANITIZE)
    message(FATAL_ERROR "ROOMCAST_TSAN and ROOMCAST_SANITIZE are mutually exclusive")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-tsan)
  endif()
  add_link_options(-fsanitize=thread)
endif()
if(ROOMCAST_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ROOMCAST_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
  endif()
  # Everything is instrumented for coverage and checked by ASan and UBSan; only
  # the fuzz targets link libFuzzer's main (-fsanitize=fuzzer, in fuzz/).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O3 -g -DNDEBUG")
# The ThreadSanitizer tree (scripts/test) is built for its reports, not its
# speed: -O1 (TSan's own advice is -O1 or -O2) and line tables only (-g1: a
# report's stacks keep their files and lines) build it in about half the time
# of -O3 -g.
if(ROOMCAST_TSAN)
  set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O1 -g1 -DNDEBUG")
endif()

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(glm REQUIRED)
find_package(TBB REQUIRED)
find_package(PNG REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(Boost 1.81 REQUIRED COMPONENTS json)
find_package(CLI11 REQUIRED)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
# The video stream: OpenH264 and libvpx encode, libyuv converts RGBA to I420
# (Debian ships no pkg-config file for libyuv).
pkg_check_modules(OPENH264 REQUIRED IMPORTED_TARGET openh264)
pkg_check_modules(VPX REQUIRED IMPORTED_TARGET vpx)
find_library(LIBYUV_LIBRARY yuv REQUIRED)
find_path(LIBYUV_INCLUDE_DIR libyuv.h REQUIRED)
add_library(roomcast_libyuv INTERFACE)
target_link_libraries(roomcast_libyuv INTERFACE ${LIBYUV_LIBRARY})
target_include_directories(roomcast_libyuv SYSTEM INTERFACE ${LIBYUV_INCLUDE_DIR})

# Each layer's headers are reachable only through an include root of its own
# (a folder holding one link to the layer's sources), which a target gets by
# linking the layer: a file that includes a header of a layer its target does
# not link fails to build, so the layers depend one way only.
function(roomcast_include_root target path)
  set(root "${CMAKE_BINARY_DIR}/include/${target}")
  # A build tree configured before a folder was split holds a link where a
  # folder of links now goes (bench/ where bench/support/ is): remove such a
  # link, never follow it, or the new links would land in the sources.
  set(prefix "${root}")
  string(REPLACE "/" ";" parts "${path}")
  list(POP_BACK parts)
  foreach(part IN LISTS parts)
    set(prefix "${prefix}/${part}")
    if(IS_SYMLINK "${prefix}")
      file(REMOVE "${prefix}")
    endif()
  endforeach()
  get_filename_component(parent "${root}/${path}" DIRECTORY)
  file(MAKE_DIRECTORY "${parent}")
  file(CREATE_LINK "${PROJECT_SOURCE_DIR}/${path}" "${root}/${path}" SYMBOLIC)
  target_include_directories(${target} PUBLIC "$<BUILD_INTERFACE:${root}>")
endfunction()

add_subdirectory(common)
add_subdirectory(renderer)
add_subdirectory(codecs)
add_subdirectory(level)
add_subdirectory(collision)
add_subdirectory(server)
add_subdirectory(tools)
if(ROOMCAST_FUZZ)
  add_subdirectory(fuzz)
endif()

if(ROOMCAST_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(ROOMCAST_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
