# The benchmarks, one folder per subject (README.md has the table). Each folder
# sees only its own headers and support/'s (roomcast_include_root), so the
# subjects share code through support/ and never with each other.
#
# Every tool is written to this folder of the build (build/release/bench/...),
# whichever subject it belongs to: the scripts, the browser tests and the tools
# themselves (support/server_process.cpp finds ../server/roomcast) look there.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")

add_subdirectory(support)
add_subdirectory(render)
add_subdirectory(stream)
add_subdirectory(latency)
add_subdirectory(soak)
add_subdirectory(collision)
