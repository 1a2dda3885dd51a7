# Collision: the level's triangles as a Bullet collision world (one per
# running session, each asset's BVH shared by its instances) and the walker
# that moves an upright capsule through it. Beside the level layer: it reads
# the renderer's scene, and the session links it; the renderer never sees Bullet.
pkg_check_modules(BULLET REQUIRED bullet)
add_library(roomcast_collision STATIC
  collision_world.cpp
  walker.cpp
)
roomcast_include_root(roomcast_collision collision)
# Bullet's headers are the system's: their warnings are not ours.
target_include_directories(roomcast_collision SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
target_link_libraries(roomcast_collision PUBLIC roomcast_renderer PRIVATE BulletCollision LinearMath)
