#include "renderer/transform.hpp"

#include <gtest/gtest.h>

#include <glm/glm.hpp>

#include <cmath>
#include <memory>

namespace roomcast::render {
namespace {

constexpr double eps = 1e-9;

void expect_near(const glm::dvec3& a, const glm::dvec3& b, double tol = eps) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

glm::dvec3 apply(const glm::dmat4& m, const glm::dvec3& p) {
  const glm::dvec4 r = m * glm::dvec4(p, 1.0);
  return glm::dvec3(r) / r.w;
}

std::shared_ptr<mesh> box_mesh(glm::vec3 lo, glm::vec3 hi) {
  auto m = std::make_shared<mesh>();
  m->bounds.add(lo);
  m->bounds.add(hi);
  return m;
}

TEST(CameraForward, FollowsTheProtocol) {
  expect_near(camera_forward({{}, 0, 0}), {0, 0, -1});
  // Positive yaw turns left: yaw 90 looks toward -X.
  expect_near(camera_forward({{}, 90, 0}), {-1, 0, 0});
  expect_near(camera_forward({{}, -90, 0}), {1, 0, 0});
  expect_near(camera_forward({{}, 0, 90}), {0, 1, 0});
  const double c = std::cos(glm::radians(30.0)), s = std::sin(glm::radians(30.0));
  expect_near(camera_forward({{}, 0, 30}), {0, s, -c}, 1e-7);
}

TEST(ViewMatrix, MovesTheEyeToTheOriginLookingDownMinusZ) {
  const camera cam{{1, 2, 3}, 90, 0};  // looking toward -X
  const glm::dmat4 v = view_matrix(cam);
  expect_near(apply(v, {1, 2, 3}), {0, 0, 0}, 1e-6);
  // A point one metre ahead of the eye ends up at (0, 0, -1) in eye space.
  expect_near(apply(v, {0, 2, 3}), {0, 0, -1}, 1e-6);
  // +Y stays up; the eye's right is -Z when looking toward -X.
  expect_near(apply(v, {1, 3, 3}), {0, 1, 0}, 1e-6);
  expect_near(apply(v, {1, 2, 2}), {1, 0, 0}, 1e-6);
}

TEST(ProjectionMatrix, IsOpenGLPerspective) {
  const double aspect = 16.0 / 9.0;
  const glm::dmat4 p = projection_matrix(60.0, aspect);
  const double f = 1.0 / std::tan(glm::radians(30.0));
  EXPECT_NEAR(p[0][0], f / aspect, eps);
  EXPECT_NEAR(p[1][1], f, eps);
  EXPECT_NEAR(p[2][2], (1000.0 + 0.05) / (0.05 - 1000.0), eps);
  EXPECT_NEAR(p[3][2], 2.0 * 1000.0 * 0.05 / (0.05 - 1000.0), eps);
  EXPECT_NEAR(p[2][3], -1.0, eps);
  EXPECT_NEAR(p[3][3], 0.0, eps);
  // The near and far planes map to -1 and +1.
  EXPECT_NEAR(apply(p, {0, 0, -0.05}).z, -1.0, 1e-9);
  EXPECT_NEAR(apply(p, {0, 0, -1000}).z, 1.0, 1e-9);
}

TEST(ModelMatrix, BasePivotPutsTheBottomCentreAtThePosition) {
  model_instance m;
  m.mesh = box_mesh({-1, 2, 4}, {3, 6, 8});
  m.position = {10, 0, 0};
  m.pivot = pivot_mode::base;
  // Bottom centre of the box: (1, 2, 6).
  expect_near(apply(model_matrix(m), {1, 2, 6}), {10, 0, 0});
  expect_near(apply(model_matrix(m), {3, 6, 8}), {12, 4, 2});
}

TEST(ModelMatrix, CenterAndOriginPivots) {
  model_instance m;
  m.mesh = box_mesh({-1, 2, 4}, {3, 6, 8});
  m.pivot = pivot_mode::center;
  expect_near(apply(model_matrix(m), {1, 4, 6}), {0, 0, 0});
  m.pivot = pivot_mode::origin;
  m.position = {1, 1, 1};
  expect_near(apply(model_matrix(m), {0, 0, 0}), {1, 1, 1});
}

TEST(ModelMatrix, RotatesXThenYThenZAndScalesFirst) {
  model_instance m;
  m.mesh = box_mesh({0, 0, 0}, {0, 0, 0});
  m.pivot = pivot_mode::origin;
  // Ry(90) turns +X to -Z (counter-clockwise seen from +Y).
  m.rotation = {0, 90, 0};
  expect_near(apply(model_matrix(m), {1, 0, 0}), {0, 0, -1});
  // Rx(90) turns +Y to +Z; Rz(90) turns +X to +Y.
  m.rotation = {90, 0, 0};
  expect_near(apply(model_matrix(m), {0, 1, 0}), {0, 0, 1});
  m.rotation = {0, 0, 90};
  expect_near(apply(model_matrix(m), {1, 0, 0}), {0, 1, 0});
  // M = Rz . Ry . Rx: x first. (0,1,0) -Rx90-> (0,0,1) -Ry90-> (1,0,0) -Rz90-> (0,1,0).
  m.rotation = {90, 90, 90};
  expect_near(apply(model_matrix(m), {0, 1, 0}), {0, 1, 0});
  // Scale applies before rotation: (1,0,0) scaled by x2 then Rz90 -> (0,2,0).
  m.rotation = {0, 0, 90};
  m.scale = {2, 3, 4};
  expect_near(apply(model_matrix(m), {1, 0, 0}), {0, 2, 0});
}

TEST(NormalMatrix, KeepsNormalsPerpendicularUnderNonUniformScale) {
  model_instance m;
  m.mesh = box_mesh({0, 0, 0}, {0, 0, 0});
  m.pivot = pivot_mode::origin;
  m.scale = {4, 1, 1};
  const glm::dmat4 world = model_matrix(m);
  // A plane x + y = 0 has normal (1,1,0); scaled by 4 in x it becomes x/4 + y = 0.
  const glm::dvec3 n = glm::normalize(normal_matrix(world) * glm::dvec3(1, 1, 0));
  expect_near(n, glm::normalize(glm::dvec3(0.25, 1, 0)));
}

TEST(Camera, PitchIsClamped) {
  EXPECT_EQ(clamped({{}, 0, 120}).pitch, 89.0f);
  EXPECT_EQ(clamped({{}, 0, -95}).pitch, -89.0f);
  EXPECT_EQ(clamped({{}, 0, 10}).pitch, 10.0f);
}

}  // namespace
}  // namespace roomcast::render
