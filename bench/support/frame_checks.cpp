#include "bench/support/frame_checks.hpp"

#include <algorithm>
#include <cstring>

namespace roomcast::bench {

namespace {

bool starts_with(std::span<const std::uint8_t> bytes, const char* magic, std::size_t n) {
  return bytes.size() >= n && std::memcmp(bytes.data(), magic, n) == 0;
}

bool complete_jpeg(std::span<const std::uint8_t> image) {
  return image.size() >= 4 && image[0] == 0xFF && image[1] == 0xD8 && image[image.size() - 2] == 0xFF &&
         image.back() == 0xD9;
}

}  // namespace

std::optional<server::frame_header> frame_checker::check(std::span<const std::uint8_t> message,
                                                         std::uint32_t last_sent_seq, int width, int height,
                                                         const std::string& format,
                                                         const std::function<void(std::string)>& note) {
  const std::optional<server::frame_header> header = server::read_frame_header(message);
  if (!header) {
    // The server's reader refuses a header with an unknown format or non-zero
    // reserved bytes as well as one without the magic; say which.
    if (message.size() >= server::frame_header_size && starts_with(message, "RCF1", 4))
      note("RCF1 header with an unknown format or non-zero reserved bytes 17..19");
    else
      note("binary message of " + std::to_string(message.size()) + " bytes without an RCF1 header");
    return std::nullopt;
  }
  const server::frame_header& h = *header;
  if (h.frame <= last_frame_)
    note("frame number " + std::to_string(h.frame) + " after " + std::to_string(last_frame_));
  if (checked_ == 0 && h.frame != 1) note("first frame is number " + std::to_string(h.frame));
  if (h.seq < last_seq_)
    note("input seq went back from " + std::to_string(last_seq_) + " to " + std::to_string(h.seq));
  if (h.seq > last_sent_seq)
    note("frame says input seq " + std::to_string(h.seq) + " was applied, last sent " +
         std::to_string(last_sent_seq));
  if (h.width != width || h.height != height)
    note("frame is " + std::to_string(h.width) + "x" + std::to_string(h.height) + ", view is " +
         std::to_string(width) + "x" + std::to_string(height));
  const bool server_picks = format == "auto" && h.format != server::frame_format::png;
  const auto want = server_picks       ? h.format
                    : format == "png"  ? server::frame_format::png
                    : format == "h264" ? server::frame_format::h264
                                       : server::frame_format::jpeg;
  if (h.format != want)
    note("frame format " + std::to_string(int(h.format)) + ", asked " + std::to_string(int(want)));
  const auto image = message.subspan(server::header_bytes(h));
  if (want == server::frame_format::jpeg && !complete_jpeg(image))
    note("frame " + std::to_string(h.frame) + " is not a complete JPEG (SOI..EOI)");
  if (want == server::frame_format::h264 && last_format_ != want && !h.keyframe)
    note("the first H.264 frame is not a keyframe");
  if (want == server::frame_format::png && !starts_with(image, "\x89PNG\r\n\x1a\n", 8))
    note("frame " + std::to_string(h.frame) + " is not a PNG");
  last_frame_ = h.frame;
  last_format_ = h.format;
  last_seq_ = std::max(last_seq_, h.seq);
  ++checked_;
  return header;
}

void frame_totals::add(const server::frame_header& h, std::size_t message_size) {
  ++frames;
  bytes += message_size;
  render_us += h.render_us;
  encode_us += h.encode_us;
  if (h.format == server::frame_format::h264) ++h264_frames;
}

frame_totals& frame_totals::operator+=(const frame_totals& other) {
  frames += other.frames;
  bytes += other.bytes;
  render_us += other.render_us;
  encode_us += other.encode_us;
  h264_frames += other.h264_frames;
  return *this;
}

double frame_totals::render_ms() const {
  return frames ? double(render_us) / double(frames) / 1000.0 : 0;
}

double frame_totals::encode_ms() const {
  return frames ? double(encode_us) / double(frames) / 1000.0 : 0;
}

double frame_totals::kib_per_frame() const {
  return frames ? double(bytes) / double(frames) / 1024.0 : 0;
}

}  // namespace roomcast::bench
