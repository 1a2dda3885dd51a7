#include "server/stream/client_stream.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <boost/json/object.hpp>
#include <boost/json/serialize.hpp>

#include "server/stream/frame_formats.hpp"
#include "server/stream/frame_header.hpp"

namespace roomcast::server {
namespace {

namespace json = boost::json;

// A video view still this long (no camera, view or scene change) gets its
// picture again once as a keyframe at refresh_bitrate_factor times its
// size's bitrate: a low QP, so the still picture is sharp, then nothing
// until something changes.
constexpr std::chrono::milliseconds still_refresh_delay{300};
constexpr int refresh_bitrate_factor = 8;

// A view is rendered at half its size on a slow link (rate_control) only
// when the half is at least this large.
constexpr int min_halved_width = 320, min_halved_height = 180;

}  // namespace

client_stream::client_stream(const view_settings& view, std::uint32_t initial_window,
                             std::uint32_t max_window, bool half_under_load)
    : view_(view),
      window_(initial_window, std::max(initial_window, max_window)),
      rate_(default_bitrate_kbps(view.width, view.height)),
      half_under_load_(half_under_load) {}

void client_stream::start(std::optional<int> width, std::optional<int> height, bool takes_video,
                          bool header_camera) {
  if (width) view_.width = *width;
  if (height) view_.height = *height;
  // Video when the client decodes it and the server sends it; else JPEG.
  takes_video_ = takes_video;
  if (takes_video_) view_.format = frame_format::h264;
  header_camera_ = header_camera;
}

void client_stream::set_view(const view_settings& next, bool format_asked) {
  if (format_asked) format_asked_ = true;
  if (next != view_) dirty_ = true;
  // A new size or a return to the stream starts it again from a keyframe.
  if (next.width != view_.width || next.height != view_.height || next.format != view_.format)
    keyframe_wanted_ = true;
  view_ = next;
}

void client_stream::keyframe_asked() {
  if (!is_video(view_)) return;
  keyframe_wanted_ = true;
  dirty_ = true;
}

client_stream::clock::duration client_stream::frame_period() const {
  return std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(1.0 / stream_fps()));
}

double client_stream::stream_fps() const {
  return view_.max_fps * (is_video(view_) ? rate_.frame_rate_share() : 1.0);
}

// A frame starts when the view changed, none is rendering, the client is not
// too far behind and max_fps allows.
client_stream::decision client_stream::next(clock::time_point now) {
  window_.check_stall(now);
  decision d;
  if (in_render_) return d;
  if (!dirty_) {
    // Still: the one sharper frame, once the window has room for it (an ack asks again).
    if (!pending_ && !window_.full() && !frame_in_write_ && refresh_due(now, d.wake)) d.next = step::refresh;
    return d;
  }
  // A frame already waits and cannot go yet: the client's send window is full
  // (an ack asks again), or its socket is still taking the previous frame
  // (frame_written, then the session asks again). Rendering more would only
  // replace it, so a client that stops reading costs no render time.
  // A video frame that waits is never replaced: the next is rendered once it is sent.
  if (pending_ && (window_.full() || frame_in_write_ || is_video(pending_view_.view))) return d;
  const auto earliest = last_render_ + frame_period();
  if (now < earliest) {
    d.wake = earliest;
    return d;
  }
  d.next = step::render;
  return d;
}

bool client_stream::refresh_due(clock::time_point now, std::optional<clock::time_point>& wake) const {
  if (!refresh_at_ || !is_video(view_)) return false;
  if (now < *refresh_at_) {
    wake = *refresh_at_;
    return false;
  }
  return true;
}

stream_frame client_stream::begin_frame(clock::time_point now, const render::camera& camera, bool refresh) {
  dirty_ = false;
  last_render_ = now;
  // A frame of a change owes a sharper one once the view stays still.
  refresh_at_ = refresh ? std::nullopt : std::optional(now + still_refresh_delay);
  stream_frame f{.shown = {camera, view_}, .header_camera = header_camera_};
  if (is_video(f.shown.view)) plan_video(f, refresh);
  in_render_ = f.shown;
  return f;
}

void client_stream::plan_video(stream_frame& f, bool refresh) {
  view_settings& v = f.shown.view;
  // H.264 pictures have an even width and height: an odd view loses a column or row.
  v.width &= ~1;
  v.height &= ~1;
  if (!video_) video_ = std::make_shared<video_stream>();
  f.video = video_;
  f.keyframe = std::exchange(keyframe_wanted_, false) || refresh;
  const int size_kbps = default_bitrate_kbps(v.width, v.height);
  const bool halvable = v.width >= min_halved_width * 2 && v.height >= min_halved_height * 2;
  rate_.set_max(size_kbps);
  rate_.allow_half_size(halvable);
  f.bitrate_kbps = refresh ? size_kbps * refresh_bitrate_factor : rate_.bitrate_kbps();
  // Under load a still view's one sharper frame is still full size: it is one frame.
  const bool for_load = !rate_.half_size() && halvable && half_under_load_ && load_.half_size() && !refresh;
  in_render_half_ = rate_.half_size() || for_load;
  if (in_render_half_) {
    // Under half the floor (rate_control) or under load (render_load): half
    // the width and height; the page scales the picture to its view, and
    // picks are in the frame's pixels.
    v.width = (v.width / 2) & ~1;
    v.height = (v.height / 2) & ~1;
    if (refresh) f.bitrate_kbps /= 4;
    // A quarter of the pixels needs no more than its own size's bitrate.
    if (for_load) f.bitrate_kbps = std::min(f.bitrate_kbps, default_bitrate_kbps(v.width, v.height));
  }
}

client_stream::rendered_outcome client_stream::rendered(clock::time_point now,
                                                        std::shared_ptr<std::vector<std::uint8_t>> message) {
  const double took = std::chrono::duration<double>(now - last_render_).count();
  render_seconds_ = render_seconds_ == 0 ? took : render_seconds_ + (took - render_seconds_) / 8;
  const frame_view v = *std::exchange(in_render_, std::nullopt);
  if (message && is_video(v.view))
    load_.rendered(took, std::exchange(in_render_half_, false),
                   std::chrono::duration<double>(frame_period()).count(), now);
  rendered_outcome out;
  if (!message) {
    if (is_video(v.view)) keyframe_wanted_ = true;
    return out;
  }
  out.replaced = pending_ != nullptr;
  out.ready = true;
  pending_ = std::move(message);
  pending_view_ = v;
  return out;
}

std::shared_ptr<std::vector<std::uint8_t>> client_stream::take_frame(clock::time_point now) {
  if (!pending_) return nullptr;
  if (window_.full()) {
    window_blocked_ = true;  // the link sets the pace; see rate_control
    return nullptr;
  }
  ++frames_sent_;
  window_.sent(frames_sent_, pending_->size(), now);
  set_frame_number(*pending_, frames_sent_);
  sent_view_ = pending_view_;
  frame_in_write_ = true;
  return std::exchange(pending_, nullptr);
}

client_stream::ack_outcome client_stream::acked(std::uint32_t frame, std::chrono::milliseconds held,
                                                clock::time_point now) {
  ack_outcome out;
  if (frame > frames_sent_) {
    out.error = "ack.frame: frame " + std::to_string(frame) + " was not sent";
    return out;
  }
  window_.acked(frame, now, held);
  // Frames that waited for the window while the client set the pace waited
  // for the client: they are no sign of a slow link.
  const bool client_paced = window_.take_client_paced();
  const bool link_limited = std::exchange(window_blocked_, false) && !client_paced;
  rate_.update(window_.recent_min_rtt_seconds(), window_.min_rtt_seconds(),
               window_.delivery_rate_bytes_per_second(), now, link_limited);
  out.format_change = pick_format(now);
  out.report = report(now);
  // A frame that waited while the client was behind is stale once the view has
  // changed since it was rendered: the newest picture wins, so render afresh
  // rather than send the old one.
  if (pending_ && dirty_ && !in_render_ && !frame_in_write_ && !is_video(pending_view_.view)) {
    pending_.reset();
    out.replaced = true;
  }
  return out;
}

std::string client_stream::pick_format(clock::time_point now) {
  if (!takes_video_ || format_asked_) return {};
  const format_inputs in{window_.min_rtt_seconds(), window_.burst_rate_bytes_per_second(),
                         jpeg_bytes_per_second(view_.width, view_.height, view_.max_fps), render_seconds_,
                         std::chrono::duration<double>(frame_period()).count()};
  const frame_format was = view_.format;
  view_.format = format_pick_.update(in, now);
  if (view_.format == was) return {};
  // A return to video starts the stream again; the stream message says so at once.
  if (is_video(view_)) keyframe_wanted_ = true;
  dirty_ = true;
  last_report_ = {};
  return format_pick_.why();
}

std::string client_stream::report(clock::time_point now) {
  if (now - last_report_ < std::chrono::seconds(1) || window_.min_rtt_seconds() <= 0) return {};
  last_report_ = now;
  json::object out{{"type", "stream"},
                   {"format", spec_of(view_.format).name},
                   {"window", window_.frames()},
                   {"rtt_ms", std::round(window_.smoothed_rtt_seconds() * 10000) / 10},
                   {"min_rtt_ms", std::round(window_.min_rtt_seconds() * 10000) / 10},
                   {"delivery_kbps", std::round(window_.delivery_rate_bytes_per_second() * 8 / 1000)}};
  if (is_video(view_)) {
    out["bitrate_kbps"] = rate_.bitrate_kbps();
    out["max_fps"] = std::round(stream_fps() * 10) / 10;
    // The frames' size: half the view's on a link under half the floor or
    // while the server cannot keep up, and which of the two.
    if (sent_view_) out["size"] = json::array{sent_view_->view.width, sent_view_->view.height};
    if (sent_view_ && sent_view_->view.width < (view_.width & ~1))
      out["half_for"] = rate_.half_size() ? "link" : "load";
  }
  if (takes_video_ && !format_asked_) out["format_why"] = format_pick_.why();
  return json::serialize(out);
}

}  // namespace roomcast::server
