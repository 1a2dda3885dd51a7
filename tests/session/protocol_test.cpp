#include "server/session/protocol.hpp"

#include <gtest/gtest.h>

#include <string>

namespace roomcast::server {
namespace {

template <class T>
T command_of(std::string_view text, std::optional<std::uint32_t>* seq = nullptr) {
  parse_result r = parse_client_message(text);
  if (const auto* e = std::get_if<protocol_error>(&r)) {
    ADD_FAILURE() << text << ": " << e->message;
    return T{};
  }
  auto& m = std::get<client_message>(r);
  if (seq) *seq = m.seq;
  const T* c = std::get_if<T>(&m.cmd);
  if (!c) {
    ADD_FAILURE() << text << ": another command";
    return T{};
  }
  return *c;
}

protocol_error error_of(std::string_view text) {
  parse_result r = parse_client_message(text);
  if (const auto* e = std::get_if<protocol_error>(&r)) return *e;
  ADD_FAILURE() << text << ": parsed";
  return {};
}

TEST(Protocol, Hello) {
  std::optional<std::uint32_t> seq;
  const auto h = command_of<hello_cmd>(
      R"({"type":"hello","protocol":1,"session":"lobby","token":"t","name":"Ann","width":1280,"height":720,"seq":1,"extra":{}})",
      &seq);
  EXPECT_EQ(h.session, "lobby");
  EXPECT_EQ(h.token, "t");
  EXPECT_EQ(h.name, "Ann");
  EXPECT_EQ(h.width, 1280);
  EXPECT_EQ(h.height, 720);
  EXPECT_EQ(seq, 1u);
  const auto minimal = command_of<hello_cmd>(R"({"type":"hello","protocol":1,"session":"s"})");
  EXPECT_EQ(minimal.token, "");
  EXPECT_FALSE(minimal.width);
  EXPECT_EQ(minimal.frame_header, 1);
  EXPECT_EQ(
      command_of<hello_cmd>(R"({"type":"hello","protocol":1,"session":"s","frame_header":2})").frame_header,
      2);
}

TEST(Protocol, HelloErrors) {
  EXPECT_EQ(error_of(R"({"type":"hello","protocol":2,"session":"s"})").message, "hello.protocol: must be 1");
  EXPECT_EQ(error_of(R"({"type":"hello","session":"s"})").message, "hello.protocol: must be 1");
  EXPECT_EQ(error_of(R"({"type":"hello","protocol":1})").message,
            "hello.session: must be a non-empty string of at most 64 bytes");
  EXPECT_EQ(error_of(R"({"type":"hello","protocol":1,"session":"s","width":15})").message,
            "hello.width: must be an integer in 16..3840");
  EXPECT_EQ(error_of(R"({"type":"hello","protocol":1,"session":"s","token":5})").kind,
            error_kind::invalid_argument);
  EXPECT_EQ(error_of(R"({"type":"hello","protocol":1,"session":"s","name":")" + std::string(65, 'n') + "\"}")
                .message,
            "hello.name: must be a string of at most 64 bytes");
  EXPECT_EQ(error_of(R"({"type":"hello","protocol":1,"session":"s","frame_header":0})").message,
            "hello.frame_header: must be an integer in 1..255");
  EXPECT_EQ(error_of(R"({"type":"hello","protocol":1,"session":"s","frame_header":"2"})").kind,
            error_kind::invalid_argument);
}

TEST(Protocol, KeyAndKeys) {
  const auto k = command_of<key_cmd>(R"({"type":"key","code":"KeyW","down":true})");
  EXPECT_EQ(k.code, "KeyW");
  EXPECT_TRUE(k.down);
  EXPECT_EQ(error_of(R"({"type":"key","code":"KeyW"})").message, "key.down: must be true or false");
  EXPECT_EQ(error_of(R"({"type":"key","code":"","down":true})").message,
            "key.code: must be a non-empty string of at most 64 bytes");
  const auto ks = command_of<keys_cmd>(R"({"type":"keys","down":["KeyW","ShiftLeft"]})");
  EXPECT_EQ(ks.down, (std::vector<std::string>{"KeyW", "ShiftLeft"}));
  EXPECT_TRUE(command_of<keys_cmd>(R"({"type":"keys","down":[]})").down.empty());
  EXPECT_EQ(error_of(R"({"type":"keys","down":[1]})").kind, error_kind::invalid_argument);
  EXPECT_EQ(error_of(R"({"type":"keys"})").kind, error_kind::invalid_argument);
}

TEST(Protocol, LookAndSetCamera) {
  const auto l = command_of<look_cmd>(R"({"type":"look","dyaw":-2.5,"dpitch":1})");
  EXPECT_DOUBLE_EQ(l.dyaw, -2.5);
  EXPECT_DOUBLE_EQ(l.dpitch, 1.0);
  EXPECT_EQ(error_of(R"({"type":"look","dyaw":"left"})").kind, error_kind::invalid_argument);
  EXPECT_EQ(error_of(R"({"type":"look","dyaw":1e400})").message.substr(0, 10), "look.dyaw:");
  const auto c =
      command_of<set_camera_cmd>(R"({"type":"set_camera","position":[1,2,3],"yaw":10,"pitch":-5})");
  EXPECT_EQ(c.position, (level::vec3{1, 2, 3}));
  EXPECT_EQ(c.yaw, 10.0);
  EXPECT_EQ(c.pitch, -5.0);
  EXPECT_EQ(error_of(R"({"type":"set_camera","position":[1,2]})").message.substr(0, 20),
            "set_camera.position:");
  EXPECT_EQ(error_of(R"({"type":"set_camera","position":[1,-1e400,3]})").kind, error_kind::invalid_argument);
  EXPECT_EQ(error_of(R"({"type":"set_camera","position":[1,1e7,3]})").kind, error_kind::invalid_argument);
  EXPECT_EQ(error_of(R"({"type":"set_camera","yaw":1e300})").kind, error_kind::invalid_argument);
}

TEST(Protocol, View) {
  const auto v = command_of<view_cmd>(
      R"({"type":"view","width":640,"height":480.0,"format":"png","quality":90,"max_fps":30})");
  EXPECT_EQ(v.width, 640);
  EXPECT_EQ(v.height, 480);
  EXPECT_EQ(v.format, frame_format::png);
  EXPECT_EQ(v.quality, 90);
  EXPECT_EQ(v.max_fps, 30);
  const view_settings applied = apply(view_settings{}, v);
  EXPECT_EQ(applied.width, 640);
  EXPECT_EQ(applied.format, frame_format::png);
  EXPECT_EQ(apply(view_settings{}, command_of<view_cmd>(R"({"type":"view"})")), view_settings{});

  EXPECT_EQ(error_of(R"({"type":"view","width":3841})").message,
            "view.width: must be an integer in 16..3840");
  EXPECT_EQ(error_of(R"({"type":"view","height":2161})").message,
            "view.height: must be an integer in 16..2160");
  EXPECT_EQ(error_of(R"({"type":"view","width":640.5})").kind, error_kind::invalid_argument);
  EXPECT_EQ(error_of(R"({"type":"view","quality":0})").message, "view.quality: must be an integer in 1..100");
  EXPECT_EQ(error_of(R"({"type":"view","max_fps":121})").message,
            "view.max_fps: must be an integer in 1..120");
  EXPECT_EQ(error_of(R"({"type":"view","format":"gif"})").message,
            R"(view.format: must be "jpeg", "png" or "h264")");
  EXPECT_EQ(error_of(R"({"type":"view","width":1e400})").kind, error_kind::invalid_argument);
  EXPECT_EQ(error_of(R"({"type":"view","width":18446744073709551615})").kind, error_kind::invalid_argument);
}

TEST(Protocol, AckSelectPickEdit) {
  EXPECT_EQ(command_of<ack_cmd>(R"({"type":"ack","frame":7})").frame, 7u);
  EXPECT_EQ(error_of(R"({"type":"ack","frame":0})").message,
            "ack.frame: must be an integer in 1..4294967295");
  EXPECT_EQ(error_of(R"({"type":"ack"})").kind, error_kind::invalid_argument);
  EXPECT_EQ(command_of<ack_cmd>(R"({"type":"ack","frame":7})").held_ms, 0u);
  EXPECT_EQ(command_of<ack_cmd>(R"({"type":"ack","frame":7,"held_ms":35})").held_ms, 35u);
  EXPECT_EQ(error_of(R"({"type":"ack","frame":7,"held_ms":-1})").message,
            "ack.held_ms: must be an integer in 0..60000");
  EXPECT_EQ(error_of(R"({"type":"ack","frame":7,"held_ms":1e300})").kind, error_kind::invalid_argument);
  EXPECT_EQ(error_of(R"({"type":"ack","frame":7,"held_ms":2.5})").kind, error_kind::invalid_argument);
  EXPECT_EQ(command_of<select_cmd>(R"({"type":"select","id":"m3"})").id, "m3");
  EXPECT_FALSE(command_of<select_cmd>(R"({"type":"select","id":null})").id);
  EXPECT_EQ(error_of(R"({"type":"select","id":3})").kind, error_kind::invalid_argument);
  EXPECT_EQ(command_of<select_cmd>(R"({"type":"select","id":"m3"})").ids, (std::vector<std::string>{"m3"}));
  const auto many = command_of<select_cmd>(R"({"type":"select","ids":["l2","m1"],"id":"m7"})");
  EXPECT_EQ(many.id, "l2");
  EXPECT_EQ(many.ids, (std::vector<std::string>{"l2", "m1"}));
  EXPECT_FALSE(command_of<select_cmd>(R"({"type":"select","ids":[]})").id);
  EXPECT_EQ(error_of(R"({"type":"select","ids":[1]})").message.substr(0, 11), "select.ids:");
  const auto p = command_of<pick_cmd>(R"({"type":"pick","x":640,"y":360})");
  EXPECT_EQ(p.x, 640);
  EXPECT_EQ(p.y, 360);
  EXPECT_EQ(error_of(R"({"type":"pick","x":-1,"y":0})").message.substr(0, 7), "pick.x:");
  const auto e = command_of<edit_cmd>(R"({"type":"edit","op":"undo"})");
  EXPECT_EQ(e.op.at("op").as_string(), "undo");
}

TEST(Protocol, SeqIsEchoedInErrors) {
  const auto e = error_of(R"({"type":"view","seq":12,"width":1})");
  EXPECT_EQ(e.seq, 12u);
  EXPECT_EQ(error_of(R"({"type":"nope","seq":3})").seq, 3u);
  EXPECT_EQ(error_of(R"({"type":"view","seq":-1})").message, "seq: must be an integer in 0..4294967295");
  EXPECT_EQ(error_of(R"({"type":"view","seq":4294967296})").kind, error_kind::invalid_argument);
  EXPECT_FALSE(error_of(R"({"type":"view","seq":"x"})").seq);
}

TEST(Protocol, MalformedMessages) {
  EXPECT_EQ(error_of("").kind, error_kind::bad_json);
  EXPECT_EQ(error_of("{").kind, error_kind::bad_json);
  EXPECT_EQ(error_of("[]").kind, error_kind::bad_json);
  EXPECT_EQ(error_of("42").kind, error_kind::bad_json);
  EXPECT_EQ(error_of(R"({"type":3})").kind, error_kind::bad_json);
  EXPECT_EQ(error_of(R"({"seq":1})").kind, error_kind::bad_json);
  EXPECT_EQ(error_of(std::string(100, '[')).kind, error_kind::bad_json);  // too deep
  const auto unknown = error_of(R"({"type":"dance"})");
  EXPECT_EQ(unknown.kind, error_kind::unknown_type);
  EXPECT_EQ(unknown.message, R"(unknown message type "dance")");
  EXPECT_EQ(to_string(error_kind::not_joined), "not_joined");
  EXPECT_EQ(to_string(error_kind::asset_error), "asset_error");
  EXPECT_EQ(to_string(error_kind::conflict), "conflict");
}

// Clients switch on these names (the page's words for each, docs/sessions.md):
// every code has its own, and none changes.
TEST(Protocol, ErrorAndEndCodesHaveTheirDocumentedNames) {
  const std::pair<error_kind, std::string_view> errors[] = {
      {error_kind::bad_json, "bad_json"},
      {error_kind::unknown_type, "unknown_type"},
      {error_kind::not_joined, "not_joined"},
      {error_kind::unauthorized, "unauthorized"},
      {error_kind::forbidden, "forbidden"},
      {error_kind::not_found, "not_found"},
      {error_kind::invalid_argument, "invalid_argument"},
      {error_kind::too_large, "too_large"},
      {error_kind::rate_limited, "rate_limited"},
      {error_kind::asset_error, "asset_error"},
      {error_kind::conflict, "conflict"},
      {error_kind::internal, "internal"},
      {error_kind::duplicate, "duplicate"},
      {error_kind::full, "full"},
      {error_kind::read_only, "read_only"},
  };
  for (const auto& [kind, name] : errors) EXPECT_EQ(to_string(kind), name);
  const std::pair<end_code, std::string_view> ends[] = {
      {end_code::unauthorized, "unauthorized"},
      {end_code::link_regenerated, "link_regenerated"},
      {end_code::full, "full"},
      {end_code::too_large, "too_large"},
      {end_code::stopping, "stopping"},
  };
  for (const auto& [code, name] : ends) EXPECT_EQ(to_string(code), name);
}

TEST(Protocol, EveryMessageTypeReachesItsParser) {
  EXPECT_TRUE(command_of<key_cmd>(R"({"type":"key","code":"KeyW","down":true})").down);
  EXPECT_EQ(command_of<ack_cmd>(R"({"type":"ack","frame":3})").frame, 3u);
  EXPECT_EQ(command_of<regenerate_link_cmd>(R"({"type":"regenerate_link","role":"editor"})").role,
            participant_role::editor);
  EXPECT_EQ(command_of<edit_cmd>(R"({"type":"edit","op":"set_ambient","ambient":1})").op.at("op"),
            "set_ambient");
  EXPECT_EQ(command_of<handles_cmd>(R"({"type":"handles","kind":"scale"})").kind, render::handle_kind::scale);
  EXPECT_EQ(command_of<handles_cmd>(R"({"type":"handles","kind":"none"})").kind, render::handle_kind::none);
  EXPECT_NE(error_of(R"({"type":"handles","kind":"shear"})").message.find("handles.kind"), std::string::npos);
  EXPECT_NE(error_of(R"({"type":"handles"})").message.find("handles.kind"), std::string::npos);
}

TEST(Protocol, UnknownFieldsAndNullsAreIgnored) {
  const auto v = command_of<view_cmd>(R"({"type":"view","width":null,"colour":"red","height":100})");
  EXPECT_FALSE(v.width);
  EXPECT_EQ(v.height, 100);
}

// hide carries the whole set of ids this client's frames leave out.
TEST(Protocol, HideTakesTheWholeListOfIds) {
  EXPECT_EQ(command_of<hide_cmd>(R"({"type":"hide","seq":3,"ids":["m3","s1","m3"]})").ids,
            (std::vector<std::string>{"m3", "s1"}));
  EXPECT_TRUE(command_of<hide_cmd>(R"({"type":"hide","ids":[]})").ids.empty());
  const std::string rule = "hide.ids: must be an array of at most 1000 non-empty strings of at most 64 bytes";
  EXPECT_EQ(error_of(R"({"type":"hide"})").message, rule);
  EXPECT_EQ(error_of(R"({"type":"hide","ids":"m3"})").message, rule);
  EXPECT_EQ(error_of(R"({"type":"hide","ids":[""]})").kind, error_kind::invalid_argument);
}

TEST(Protocol, LockAndUnlockTakeListsOfIds) {
  EXPECT_EQ(command_of<lock_cmd>(R"({"type":"lock","seq":2,"ids":["m3","l1","m3"]})").ids,
            (std::vector<std::string>{"m3", "l1"}));
  EXPECT_FALSE(command_of<unlock_cmd>(R"({"type":"unlock"})").ids);
  EXPECT_EQ(command_of<unlock_cmd>(R"({"type":"unlock","ids":["m3"]})").ids,
            (std::vector<std::string>{"m3"}));
  const std::string rule = "must be an array of at most 1000 non-empty strings of at most 64 bytes";
  EXPECT_EQ(error_of(R"({"type":"lock"})").message, "lock.ids: " + rule);
  EXPECT_EQ(error_of(R"({"type":"lock","ids":"m3"})").message, "lock.ids: " + rule);
  EXPECT_EQ(error_of(R"({"type":"lock","ids":["m3",""]})").message, "lock.ids: " + rule);
  EXPECT_EQ(error_of(R"({"type":"unlock","ids":[7]})").message, "unlock.ids: " + rule);
  EXPECT_EQ(error_of(R"({"type":"lock","ids":[")" + std::string(65, 'm') + R"("]})").kind,
            error_kind::invalid_argument);
  std::string many = R"({"type":"lock","ids":[)";
  for (int i = 0; i <= 1000; ++i) many += (i ? ",\"m" : "\"m") + std::to_string(i) + "\"";
  EXPECT_EQ(error_of(many + "]}").message, "lock.ids: " + rule);
  EXPECT_EQ(to_string(error_kind::locked), "locked");
}

}  // namespace
}  // namespace roomcast::server
