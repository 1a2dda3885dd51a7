#include <cstring>

#include <vpx/vp8cx.h>
#include <vpx/vp8dx.h>
#include <vpx/vpx_decoder.h>
#include <vpx/vpx_encoder.h>

#include "codecs/video_codec.hpp"

// VP8 through libvpx: realtime deadline, no lookahead, error resilient, CBR
// without dropped frames, one thread.
namespace roomcast::render {
namespace {

std::string vpx_error(const char* what, vpx_codec_ctx_t& c) {
  const char* detail = vpx_codec_error_detail(&c);
  return std::string("vp8: ") + what + ": " + vpx_codec_error(&c) +
         (detail ? std::string(" (") + detail + ")" : "");
}

class vp8_encoder final : public video_encoder {
 public:
  vp8_encoder(const vpx_codec_enc_cfg_t& cfg, const video_settings& s) : cfg_(cfg), settings_(s) {}
  ~vp8_encoder() override { vpx_codec_destroy(&codec_); }

  result<bool> init() {
    if (vpx_codec_enc_init(&codec_, vpx_codec_vp8_cx(), &cfg_, 0) != VPX_CODEC_OK)
      return error{"vp8: the encoder refused its settings"};
    vpx_codec_control(&codec_, VP8E_SET_CPUUSED, settings_.vp8_cpu_used);
    vpx_codec_control(&codec_, VP8E_SET_NOISE_SENSITIVITY, 0u);
    vpx_codec_control(&codec_, VP8E_SET_STATIC_THRESHOLD, 1u);
    // A keyframe may take at most three frames' worth of bits, so it is not
    // many frame periods on the wire.
    vpx_codec_control(&codec_, VP8E_SET_MAX_INTRA_BITRATE_PCT, 300u);
    return true;
  }

  result<bool> encode(const yuv_picture& p, bool keyframe, std::vector<std::uint8_t>& out) override {
    if (p.width != settings_.width || p.height != settings_.height)
      return error{"vp8: the picture is not of the encoder's size"};
    vpx_image_t img;
    vpx_img_wrap(&img, VPX_IMG_FMT_I420, unsigned(p.width), unsigned(p.height), 1,
                 const_cast<std::uint8_t*>(p.data.data()));
    const vpx_enc_frame_flags_t flags = keyframe ? VPX_EFLAG_FORCE_KF : 0;
    if (vpx_codec_encode(&codec_, &img, pts_++, 1, flags, VPX_DL_REALTIME) != VPX_CODEC_OK)
      return error{vpx_error("the encoder failed", codec_)};
    out.clear();
    bool key = false;
    vpx_codec_iter_t it = nullptr;
    while (const vpx_codec_cx_pkt_t* pkt = vpx_codec_get_cx_data(&codec_, &it)) {
      if (pkt->kind != VPX_CODEC_CX_FRAME_PKT) continue;
      const auto* bytes = static_cast<const std::uint8_t*>(pkt->data.frame.buf);
      out.insert(out.end(), bytes, bytes + pkt->data.frame.sz);
      key = key || (pkt->data.frame.flags & VPX_FRAME_IS_KEY);
    }
    if (out.empty()) return error{"vp8: the encoder gave no frame"};
    return key;
  }

  void set_bitrate(int kbps) override {
    settings_.bitrate_kbps = kbps;
    cfg_.rc_target_bitrate = unsigned(kbps);
    vpx_codec_enc_config_set(&codec_, &cfg_);
  }
  const video_settings& settings() const override { return settings_; }

 private:
  vpx_codec_ctx_t codec_{};
  vpx_codec_enc_cfg_t cfg_;
  video_settings settings_;
  vpx_codec_pts_t pts_ = 0;
};

class vp8_decoder final : public video_decoder {
 public:
  ~vp8_decoder() override { vpx_codec_destroy(&codec_); }
  result<bool> init() {
    vpx_codec_dec_cfg_t cfg{};
    cfg.threads = 1;
    if (vpx_codec_dec_init(&codec_, vpx_codec_vp8_dx(), &cfg, 0) != VPX_CODEC_OK)
      return error{"vp8: no decoder could be made"};
    return true;
  }

  result<bool> decode(std::span<const std::uint8_t> frame, yuv_picture& out) override {
    if (vpx_codec_decode(&codec_, frame.data(), unsigned(frame.size()), nullptr, 0) != VPX_CODEC_OK)
      return error{vpx_error("the frame did not decode", codec_)};
    vpx_codec_iter_t it = nullptr;
    const vpx_image_t* img = vpx_codec_get_frame(&codec_, &it);
    if (!img) return false;
    const int w = int(img->d_w), h = int(img->d_h);
    out.resize(w, h);
    const auto copy = [](const unsigned char* src, int stride, std::uint8_t* dst, int cw, int ch) {
      for (int y = 0; y < ch; ++y)
        std::memcpy(dst + std::size_t(y) * std::size_t(cw), src + std::size_t(y) * std::size_t(stride),
                    std::size_t(cw));
    };
    copy(img->planes[0], img->stride[0], out.y(), w, h);
    copy(img->planes[1], img->stride[1], out.u(), w / 2, h / 2);
    copy(img->planes[2], img->stride[2], out.v(), w / 2, h / 2);
    return true;
  }

 private:
  vpx_codec_ctx_t codec_{};
};

}  // namespace

result<std::unique_ptr<video_encoder>> make_vp8_encoder(const video_settings& s) {
  vpx_codec_enc_cfg_t cfg;
  if (vpx_codec_enc_config_default(vpx_codec_vp8_cx(), &cfg, 0) != VPX_CODEC_OK)
    return error{"vp8: no default settings"};
  cfg.g_w = unsigned(s.width);
  cfg.g_h = unsigned(s.height);
  cfg.g_timebase = {1, int(s.fps)};
  cfg.g_threads = 1;
  cfg.g_lag_in_frames = 0;
  cfg.g_error_resilient = VPX_ERROR_RESILIENT_DEFAULT;
  cfg.g_pass = VPX_RC_ONE_PASS;
  cfg.rc_end_usage = VPX_CBR;
  cfg.rc_target_bitrate = unsigned(s.bitrate_kbps);
  cfg.rc_dropframe_thresh = 0;  // a frame given is a frame sent
  cfg.rc_resize_allowed = 0;
  cfg.rc_min_quantizer = 2;
  cfg.rc_max_quantizer = 56;
  cfg.rc_undershoot_pct = 50;
  cfg.rc_overshoot_pct = 50;
  cfg.rc_buf_sz = 500;  // milliseconds: a short buffer keeps frames even in size
  cfg.rc_buf_initial_sz = 300;
  cfg.rc_buf_optimal_sz = 400;
  cfg.kf_mode = VPX_KF_DISABLED;  // keyframes only when asked
  auto e = std::make_unique<vp8_encoder>(cfg, s);
  if (auto ok = e->init(); !ok) return ok.err();
  return std::unique_ptr<video_encoder>(std::move(e));
}

result<std::unique_ptr<video_decoder>> make_vp8_decoder() {
  auto d = std::make_unique<vp8_decoder>();
  if (auto ok = d->init(); !ok) return ok.err();
  return std::unique_ptr<video_decoder>(std::move(d));
}

}  // namespace roomcast::render
