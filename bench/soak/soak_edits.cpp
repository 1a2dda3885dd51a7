#include "bench/soak/soak_edits.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "bench/support/bench_support.hpp"

namespace roomcast::bench::soak {

namespace json = boost::json;

namespace {

constexpr std::size_t cap_models = 6, cap_lights = 3, cap_sprites = 3;

}  // namespace

// Weights of: model add, update, remove; light add, update, remove; sprite add,
// update, remove; sun; ambient; undo; redo. At most 6 models, 3 lights and 3
// sprites of one editor at a time.
std::array<double, edit_chooser::kinds> edit_chooser::weights(bool ids_ok) const {
  std::array<double, kinds> w{8, 25, 5, 4, 10, 3, 4, 8, 3, 6, 6, 12, 6};
  if (assets_.models.empty()) w[0] = w[1] = w[2] = 0;
  if (assets_.textures.empty()) w[6] = w[7] = w[8] = 0;
  if (!ids_ok) w[1] = w[2] = w[4] = w[5] = w[7] = w[8] = w[11] = w[12] = 0;
  if (models_.size() >= cap_models) w[0] = 0;
  if (lights_.size() >= cap_lights) w[3] = 0;
  if (sprites_.size() >= cap_sprites) w[6] = 0;
  if (models_.empty()) w[0] += w[1] + w[2], w[1] = w[2] = 0;
  if (lights_.empty()) w[3] += w[4] + w[5], w[4] = w[5] = 0;
  if (sprites_.empty()) w[6] += w[7] + w[8], w[7] = w[8] = 0;
  if (w[0] == 0 && models_.size() >= cap_models && ids_ok) w[2] += 4;  // full: make room
  if (w[3] == 0 && lights_.size() >= cap_lights && ids_ok) w[5] += 2;
  if (w[6] == 0 && sprites_.size() >= cap_sprites && ids_ok) w[8] += 2;
  return w;
}

json::object edit_chooser::choose(bool ids_ok) {
  const auto w = weights(ids_ok);
  std::discrete_distribution<int> which(w.begin(), w.end());
  const int k = which(rng_);
  if (k <= remove_model) return model_edit(k);
  if (k <= remove_light) return light_edit(k);
  if (k <= remove_sprite) return sprite_edit(k);
  return shared_edit(k);
}

json::object edit_chooser::model_edit(int which) {
  std::uniform_real_distribution<double> u(0, 1);
  if (which == add_model) {
    std::uniform_int_distribution<std::size_t> a(0, assets_.models.size() - 1);
    std::uniform_int_distribution<int> yaw(0, 359);
    return {{"op", "add_model"},
            {"asset", assets_.models[a(rng_)]},
            {"position", random_position(0, 0)},
            {"rotation", json::array{0, yaw(rng_), 0}},
            {"scale", std::round((0.6 + 0.8 * u(rng_)) * 100) / 100},
            {"color", random_colour()}};
  }
  if (which == remove_model) return {{"op", "remove_model"}, {"id", pick(models_, true)}};
  json::object op{{"op", "update_model"}, {"id", pick(models_, false)}};
  const double r = u(rng_);
  if (r < 0.5) {
    op["position"] = random_position(0, 0);
  } else if (r < 0.75) {
    std::uniform_int_distribution<int> yaw(0, 359);
    op["rotation"] = json::array{0, yaw(rng_), 0};
  } else if (r < 0.9) {
    op["color"] = random_colour();
  } else {
    op["scale"] = std::round((0.6 + 0.8 * u(rng_)) * 100) / 100;
  }
  return op;
}

json::object edit_chooser::light_edit(int which) {
  std::uniform_real_distribution<double> u(0, 1);
  if (which == add_light)
    return {{"op", "add_light"},
            {"position", random_position(1.2, 2.6)},
            {"power", std::round((1 + 5 * u(rng_)) * 10) / 10},
            {"color", random_colour()}};
  if (which == remove_light) return {{"op", "remove_light"}, {"id", pick(lights_, true)}};
  json::object op{{"op", "update_light"}, {"id", pick(lights_, false)}};
  const double r = u(rng_);
  if (r < 0.5)
    op["position"] = random_position(1.2, 2.6);
  else if (r < 0.8)
    op["power"] = std::round((1 + 5 * u(rng_)) * 10) / 10;
  else
    op["color"] = random_colour();
  return op;
}

json::object edit_chooser::sprite_edit(int which) {
  std::uniform_real_distribution<double> u(0, 1);
  if (which == add_sprite) {
    std::uniform_int_distribution<std::size_t> t(0, assets_.textures.size() - 1);
    return {{"op", "add_sprite"},
            {"texture", assets_.textures[t(rng_)]},
            {"position", random_position(0, 0)},
            {"size", json::array{0.8, 1.2}},
            {"target", random_position(0, 0)},
            {"speed", std::round((0.3 + 1.2 * u(rng_)) * 10) / 10},
            {"loop", true}};
  }
  if (which == remove_sprite) return {{"op", "remove_sprite"}, {"id", pick(sprites_, true)}};
  json::object op{{"op", "update_sprite"}, {"id", pick(sprites_, false)}};
  if (u(rng_) < 0.5) {
    op["position"] = random_position(0, 0);
  } else {
    op["target"] = random_position(0, 0);
    op["speed"] = std::round((0.3 + 1.2 * u(rng_)) * 10) / 10;
  }
  return op;
}

// The edits of what every editor shares: the sun, the ambient light, the history.
json::object edit_chooser::shared_edit(int which) {
  std::uniform_real_distribution<double> u(0, 1);
  switch (which) {
    case set_sun: {
      std::uniform_real_distribution<double> d(-0.6, 0.6);
      return {
          {"op", "set_sun"},
          {"direction", json::array{std::round(d(rng_) * 100) / 100, -1, std::round(d(rng_) * 100) / 100}},
          {"power", std::round((0.2 + 0.4 * u(rng_)) * 100) / 100}};
    }
    case set_ambient:
      return {{"op", "set_ambient"}, {"ambient", std::round((0.1 + 0.2 * u(rng_)) * 100) / 100}};
    case undo:
      return {{"op", "undo"}};
    default:
      return {{"op", "redo"}};
  }
}

void edit_chooser::track_own(const json::object& op) {
  const std::string name = json_string(op, "op");
  const std::string id = json_string(op, "id");
  if (id.empty()) return;
  auto set_for = [&](const std::string& noun) -> std::vector<std::string>* {
    if (noun == "model") return &models_;
    if (noun == "light") return &lights_;
    if (noun == "sprite") return &sprites_;
    return nullptr;
  };
  const auto underscore = name.find('_');
  if (underscore == std::string::npos) return;
  auto* own = set_for(name.substr(underscore + 1));
  if (!own) return;
  const std::string verb = name.substr(0, underscore);
  const auto at = std::find(own->begin(), own->end(), id);
  if (verb == "add" && at == own->end()) own->push_back(id);
  if (verb == "remove" && at != own->end()) own->erase(at);
}

std::string edit_chooser::pick(std::vector<std::string>& own, bool take) {
  std::uniform_int_distribution<std::size_t> d(0, own.size() - 1);
  const std::size_t i = d(rng_);
  std::string id = own[i];
  if (take) own.erase(own.begin() + std::ptrdiff_t(i));
  return id;
}

json::array edit_chooser::random_position(double y_lo, double y_hi) {
  std::uniform_real_distribution<double> ux(box_.x0, box_.x1), uz(box_.z0, box_.z1), uy(y_lo, y_hi);
  return json::array{std::round(ux(rng_) * 100) / 100, std::round(uy(rng_) * 100) / 100,
                     std::round(uz(rng_) * 100) / 100};
}

std::string edit_chooser::random_colour() {
  std::uniform_int_distribution<int> c(40, 255);
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c(rng_), c(rng_), c(rng_));
  return buf;
}

}  // namespace roomcast::bench::soak
