# What every layer uses: the result type, text, path and file helpers.
add_library(roomcast_common STATIC
  durable_file.cpp
  file_trace.cpp
  files.cpp
  paths.cpp
  text.cpp
)
roomcast_include_root(roomcast_common common)
