# The network: the listener, HTTP (static files, /api, /healthz, /metrics),
# WebSocket connections, TLS (OpenSSL) and the Origin check.
find_package(OpenSSL REQUIRED)
add_library(roomcast_net STATIC
  api_handler.cpp
  forwarded.cpp
  http_handler.cpp
  http_session.cpp
  listener.cpp
  origin.cpp
  request_target.cpp
  static_files.cpp
  tls_context.cpp
  tls_session.cpp
  websocket_session.cpp
)
roomcast_include_root(roomcast_net server/net)
target_link_libraries(roomcast_net PUBLIC roomcast_session Boost::headers OpenSSL::SSL OpenSSL::Crypto
  PRIVATE spdlog::spdlog)
# g++ 12 with -O2+ and -fsanitize reports Beast's basic_parser (boost::optional
# in content_length_unchecked) as maybe uninitialized: a false positive in Boost.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(http_session.cpp tls_session.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
endif()
