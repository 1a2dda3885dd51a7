#include "renderer/transform.hpp"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_inverse.hpp>
#include <glm/gtc/matrix_transform.hpp>

namespace roomcast::render {

glm::dvec3 pivot_point(const mesh& m, pivot_mode mode) {
  if (m.bounds.empty() || mode == pivot_mode::origin) return glm::dvec3(0.0);
  const glm::dvec3 lo(m.bounds.min), hi(m.bounds.max);
  if (mode == pivot_mode::center) return (lo + hi) * 0.5;
  return {(lo.x + hi.x) * 0.5, lo.y, (lo.z + hi.z) * 0.5};
}

glm::dmat4 model_matrix(const model_instance& model) {
  const glm::dvec3 pivot = model.mesh ? pivot_point(*model.mesh, model.pivot) : glm::dvec3(0.0);
  glm::dmat4 m = glm::translate(glm::dmat4(1.0), glm::dvec3(model.position));
  // glm::rotate is right-handed, counter-clockwise seen from the positive axis, like glRotate.
  m = glm::rotate(m, glm::radians(double(model.rotation.z)), glm::dvec3(0, 0, 1));
  m = glm::rotate(m, glm::radians(double(model.rotation.y)), glm::dvec3(0, 1, 0));
  m = glm::rotate(m, glm::radians(double(model.rotation.x)), glm::dvec3(1, 0, 0));
  m = glm::scale(m, glm::dvec3(model.scale));
  return glm::translate(m, -pivot);
}

glm::dmat3 normal_matrix(const glm::dmat4& model) {
  return glm::inverseTranspose(glm::dmat3(model));
}

glm::dvec3 camera_forward(const camera& cam) {
  const double yaw = glm::radians(double(cam.yaw));
  const double pitch = glm::radians(double(cam.pitch));
  return {-std::sin(yaw) * std::cos(pitch), std::sin(pitch), -std::cos(yaw) * std::cos(pitch)};
}

glm::dmat4 view_matrix(const camera& cam) {
  const glm::dvec3 eye(cam.position);
  return glm::lookAtRH(eye, eye + camera_forward(cam), glm::dvec3(0, 1, 0));
}

glm::dmat4 projection_matrix(double fov_deg, double aspect) {
  return glm::perspectiveRH_NO(glm::radians(fov_deg), aspect, near_plane, far_plane);
}

camera clamped(camera cam) {
  cam.pitch = std::clamp(cam.pitch, -89.0f, 89.0f);
  return cam;
}

}  // namespace roomcast::render
