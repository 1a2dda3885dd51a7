find_package(spdlog REQUIRED)
add_subdirectory(fleet)
add_subdirectory(stream)
add_subdirectory(session)
add_subdirectory(net)

# The application: the server object that wires the layers together, and main.
add_library(roomcast_server STATIC server.cpp server_fleet.cpp)
roomcast_include_root(roomcast_server server/server.hpp)
target_link_libraries(roomcast_server PUBLIC roomcast_net PRIVATE spdlog::spdlog)

add_executable(roomcast main.cpp)
target_link_libraries(roomcast PRIVATE roomcast_server CLI11::CLI11 spdlog::spdlog)
target_compile_definitions(roomcast PRIVATE
  ROOMCAST_DEFAULT_LEVELS="${PROJECT_SOURCE_DIR}/levels"
  ROOMCAST_DEFAULT_WEB="${PROJECT_SOURCE_DIR}/web")
