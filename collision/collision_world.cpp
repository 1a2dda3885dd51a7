#include "collision/collision_world.hpp"

#include <algorithm>
#include <unordered_map>
#include <utility>

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btCollisionWorld.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletCollision/CollisionShapes/btBvhTriangleMeshShape.h>
#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btScaledBvhTriangleMeshShape.h>
#include <BulletCollision/CollisionShapes/btTriangleIndexVertexArray.h>
#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

#include "renderer/transform.hpp"

namespace roomcast::collision {
namespace {

// Bullet's quantized BVH numbers a part's triangles in 21 bits: a mesh is
// handed to it in parts of at most this many triangles.
constexpr std::size_t triangles_per_part = std::size_t(1) << 20;

btVector3 bt(const glm::dvec3& v) {
  return {btScalar(v.x), btScalar(v.y), btScalar(v.z)};
}
glm::dvec3 to_glm(const btVector3& v) {
  return {v.x(), v.y(), v.z()};
}

// One asset's triangles as Bullet reads them, pointing into the shared mesh
// (which it keeps alive), and their BVH.
struct mesh_shape {
  std::shared_ptr<const render::mesh> mesh;
  btTriangleIndexVertexArray triangles;
  std::unique_ptr<btBvhTriangleMeshShape> bvh;

  explicit mesh_shape(std::shared_ptr<const render::mesh> m) : mesh(std::move(m)) {
    const std::size_t n = mesh->triangle_count();
    for (std::size_t first = 0; first < n; first += triangles_per_part) {
      btIndexedMesh part;
      part.m_numTriangles = int(std::min(triangles_per_part, n - first));
      part.m_triangleIndexBase = reinterpret_cast<const unsigned char*>(mesh->indices.data() + 3 * first);
      part.m_triangleIndexStride = 3 * sizeof(std::uint32_t);
      part.m_numVertices = int(mesh->positions.size());
      part.m_vertexBase = reinterpret_cast<const unsigned char*>(mesh->positions.data());
      part.m_vertexStride = sizeof(glm::vec3);
      part.m_indexType = PHY_INTEGER;
      part.m_vertexType = PHY_FLOAT;
      triangles.addIndexedMesh(part, PHY_INTEGER);
    }
    bvh = std::make_unique<btBvhTriangleMeshShape>(&triangles, true, true);
  }
};

// What decides a model's body: equal keys, equal bodies.
struct body_key {
  const render::mesh* mesh = nullptr;
  glm::vec3 position{0.0f}, rotation{0.0f}, scale{1.0f};
  render::pivot_mode pivot = render::pivot_mode::base;
  bool collide = true;
  bool operator==(const body_key&) const = default;
};

body_key key_of(const render::model_instance& m) {
  return {m.mesh.get(), m.position, m.rotation, m.scale, m.pivot, m.collide};
}

// One placed model. Empty (no object) when it does not collide or has no triangles.
struct body {
  body_key key;
  std::shared_ptr<mesh_shape> mesh;
  std::unique_ptr<btScaledBvhTriangleMeshShape> shape;
  std::unique_ptr<btCollisionObject> object;
};

// The closest hit that opposes the motion: a surface the capsule is leaving
// (its normal along the motion) does not stop it.
struct opposing_hit : btCollisionWorld::ConvexResultCallback {
  btVector3 motion;
  btVector3 normal{0, 1, 0};
  explicit opposing_hit(const btVector3& m) : motion(m) {}
  btScalar addSingleResult(btCollisionWorld::LocalConvexResult& r, bool normal_in_world) override {
    btVector3 n = r.m_hitNormalLocal;
    if (!normal_in_world) n = r.m_hitCollisionObject->getWorldTransform().getBasis() * n;
    if (n.dot(motion) >= 0) return m_closestHitFraction;
    m_closestHitFraction = r.m_hitFraction;
    normal = n.normalized();
    return r.m_hitFraction;
  }
};

// The penetrating contacts of the probe: the deepest depth and, per axis,
// the largest push either way (two triangles of one face must not push twice).
struct penetration : btCollisionWorld::ContactResultCallback {
  const btCollisionObject* probe;
  double depth = 0;
  glm::dvec3 most{0.0}, least{0.0};
  explicit penetration(const btCollisionObject* p) : probe(p) {}
  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper* a, int, int,
                           const btCollisionObjectWrapper*, int, int) override {
    const double d = cp.getDistance();
    if (d >= 0) return 0;
    // Separating A from B moves A along B's normal.
    const glm::dvec3 n = to_glm(cp.m_normalWorldOnB) * (a->getCollisionObject() == probe ? 1.0 : -1.0);
    const glm::dvec3 push = n * -d;
    depth = std::max(depth, -d);
    most = glm::max(most, push);
    least = glm::min(least, push);
    return 0;
  }
};

// The first triangle a ray meets, and whether the ray meets it from behind:
// against its winding, in the mesh's own (unscaled) space, so that any
// scale or turn of the model keeps the answer.
struct first_face : btCollisionWorld::RayResultCallback {
  btVector3 direction;
  bool from_behind = false;
  explicit first_face(const btVector3& d) : direction(d) {}
  btScalar addSingleResult(btCollisionWorld::LocalRayResult& r, bool) override {
    const auto* shape = static_cast<const mesh_shape*>(r.m_collisionObject->getUserPointer());
    const btCollisionWorld::LocalShapeInfo* info = r.m_localShapeInfo;
    if (!shape || !info) return m_closestHitFraction;
    const render::mesh& m = *shape->mesh;
    const std::size_t t =
        std::size_t(info->m_shapePart) * triangles_per_part + std::size_t(info->m_triangleIndex);
    if (3 * t + 2 >= m.indices.size()) return m_closestHitFraction;
    const glm::dvec3 p0(m.positions[m.indices[3 * t]]);
    const glm::dvec3 p1(m.positions[m.indices[3 * t + 1]]);
    const glm::dvec3 p2(m.positions[m.indices[3 * t + 2]]);
    const btCollisionObject& o = *r.m_collisionObject;
    const btVector3 local =
        (o.getWorldTransform().getBasis().transpose() * direction) / o.getCollisionShape()->getLocalScaling();
    from_behind = glm::dot(glm::cross(p1 - p0, p2 - p0), to_glm(local)) > 0;
    m_closestHitFraction = r.m_hitFraction;
    m_collisionObject = r.m_collisionObject;
    return r.m_hitFraction;
  }
};

}  // namespace

struct world::impl {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btCollisionWorld bullet{&dispatcher, &broadphase, &config};
  btCapsuleShape capsule;
  // Each asset's shape while some body uses it.
  std::unordered_map<const render::mesh*, std::weak_ptr<mesh_shape>> shapes;
  std::vector<body> bodies;  // scene.models[i]'s is bodies[i]

  explicit impl(const collision::capsule& c)
      : capsule(btScalar(c.radius), btScalar(std::max(0.0, c.height - 2 * c.radius))) {}
  ~impl() {
    for (body& b : bodies) drop(b);
  }

  std::shared_ptr<mesh_shape> shape_of(const std::shared_ptr<const render::mesh>& mesh) {
    std::weak_ptr<mesh_shape>& slot = shapes[mesh.get()];
    if (auto s = slot.lock()) return s;
    auto s = std::make_shared<mesh_shape>(mesh);
    slot = s;
    return s;
  }

  void drop(body& b) {
    if (b.object) bullet.removeCollisionObject(b.object.get());
  }

  body make(const render::model_instance& m) {
    body b;
    b.key = key_of(m);
    if (!m.collide || !m.mesh || m.mesh->triangle_count() == 0) return b;
    b.mesh = shape_of(m.mesh);
    b.shape = std::make_unique<btScaledBvhTriangleMeshShape>(b.mesh->bvh.get(), bt(glm::dvec3(m.scale)));
    // M = T(position) R S T(-pivot): the scaled shape applies S, the object's
    // transform R and the origin M(0), and R's columns are M's over the scale.
    const glm::dmat4 mm = render::model_matrix(m);
    btMatrix3x3 basis;
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) basis[r][c] = btScalar(mm[c][r] / double(m.scale[c]));
    b.object = std::make_unique<btCollisionObject>();
    b.object->setCollisionShape(b.shape.get());
    b.object->setWorldTransform(btTransform(basis, bt(glm::dvec3(mm[3]))));
    b.object->setCollisionFlags(btCollisionObject::CF_STATIC_OBJECT);
    b.object->setUserPointer(b.mesh.get());
    bullet.addCollisionObject(b.object.get());
    return b;
  }
};

world::world(capsule shape) : shape_(shape), impl_(std::make_unique<impl>(shape)) {}
world::~world() = default;

std::size_t world::sync(const render::scene& scene) {
  const std::lock_guard lock(mutex_);
  std::vector<body>& old = impl_->bodies;
  const auto& models = scene.models;
  // An edit changes one place: the ends that match keep their bodies.
  const std::size_t before = old.size();
  const std::size_t n = std::min(before, models.size());
  std::size_t front = 0, back = 0;
  while (front < n && old[front].key == key_of(models[front])) ++front;
  while (back < n - front && old[old.size() - 1 - back].key == key_of(models[models.size() - 1 - back]))
    ++back;
  std::vector<body> next;
  next.reserve(models.size());
  for (std::size_t i = 0; i < front; ++i) next.push_back(std::move(old[i]));
  for (std::size_t i = front; i < old.size() - back; ++i) impl_->drop(old[i]);
  for (std::size_t i = front; i < models.size() - back; ++i) next.push_back(impl_->make(models[i]));
  for (std::size_t i = old.size() - back; i < old.size(); ++i) next.push_back(std::move(old[i]));
  old = std::move(next);
  std::erase_if(impl_->shapes, [](const auto& kv) { return kv.second.expired(); });
  const std::size_t changed = models.size() - back - front;
  if (changed || front + back != before) ++revision_;
  return changed;
}

std::optional<sweep_hit> world::sweep(const glm::dvec3& from, const glm::dvec3& to) const {
  const glm::dvec3 motion = to - from;
  if (glm::dot(motion, motion) < 1e-18) return std::nullopt;
  const std::lock_guard lock(mutex_);
  opposing_hit hit(bt(motion));
  btTransform a, b;
  a.setIdentity();
  b.setIdentity();
  a.setOrigin(bt(from));
  b.setOrigin(bt(to));
  impl_->bullet.convexSweepTest(&impl_->capsule, a, b, hit);
  if (!hit.hasHit()) return std::nullopt;
  return sweep_hit{hit.m_closestHitFraction, to_glm(hit.normal)};
}

std::optional<sweep_hit> world::ray(const glm::dvec3& from, const glm::dvec3& to) const {
  const std::lock_guard lock(mutex_);
  btCollisionWorld::ClosestRayResultCallback hit(bt(from), bt(to));
  impl_->bullet.rayTest(bt(from), bt(to), hit);
  if (!hit.hasHit()) return std::nullopt;
  btVector3 n = hit.m_hitNormalWorld.normalized();
  // Triangles have two sides: the normal faces where the ray came from.
  if (n.dot(bt(to - from)) > 0) n = -n;
  return sweep_hit{hit.m_closestHitFraction, to_glm(n)};
}

overlap world::overlap_at(const glm::dvec3& center) const {
  const std::lock_guard lock(mutex_);
  btCollisionObject probe;
  probe.setCollisionShape(&impl_->capsule);
  btTransform t;
  t.setIdentity();
  t.setOrigin(bt(center));
  probe.setWorldTransform(t);
  penetration p(&probe);
  impl_->bullet.contactTest(&probe, p);
  return {p.depth, p.most + p.least};
}

bool world::inside_solid(const glm::dvec3& point) const {
  const std::lock_guard lock(mutex_);
  for (const glm::dvec3 dir : {glm::dvec3(0, 1, 0), glm::dvec3(1, 0, 0), glm::dvec3(-1, 0, 0),
                               glm::dvec3(0, 0, 1), glm::dvec3(0, 0, -1)}) {
    first_face hit(bt(dir));
    impl_->bullet.rayTest(bt(point), bt(point + dir * solid_reach), hit);
    if (!hit.hasHit() || !hit.from_behind) return false;
  }
  return true;
}

std::size_t world::bodies() const {
  const std::lock_guard lock(mutex_);
  return std::size_t(std::count_if(impl_->bodies.begin(), impl_->bodies.end(),
                                   [](const body& b) { return b.object != nullptr; }));
}

std::uint64_t world::triangles() const {
  const std::lock_guard lock(mutex_);
  std::uint64_t n = 0;
  for (const body& b : impl_->bodies)
    if (b.object) n += b.mesh->mesh->triangle_count();
  return n;
}

}  // namespace roomcast::collision
