find_package(PkgConfig REQUIRED)
pkg_check_modules(HIREDIS REQUIRED IMPORTED_TARGET hiredis)

# Fleet mode's shared state: a Redis client on hiredis, a session's keys,
# its op log and the owner's lease (docs/scale-out.md).
add_library(roomcast_fleet STATIC
  redis.cpp
  session_log.cpp
)
roomcast_include_root(roomcast_fleet server/fleet)
target_link_libraries(roomcast_fleet PUBLIC roomcast_level Boost::headers Boost::json PRIVATE PkgConfig::HIREDIS)
