#include <cstring>

#include <wels/codec_api.h>

#include "codecs/video_codec.hpp"

// H.264 through OpenH264 (Cisco's BSD encoder): baseline profile, CAVLC, one
// reference frame, realtime mode without frame skipping, one thread.
namespace roomcast::render {
namespace {

class openh264_encoder final : public video_encoder {
 public:
  openh264_encoder(ISVCEncoder* e, const video_settings& s) : enc_(e), settings_(s) {}
  ~openh264_encoder() override {
    enc_->Uninitialize();
    WelsDestroySVCEncoder(enc_);
  }

  result<bool> encode(const yuv_picture& p, bool keyframe, std::vector<std::uint8_t>& out) override {
    if (p.width != settings_.width || p.height != settings_.height)
      return error{"h264: the picture is not of the encoder's size"};
    if (keyframe) enc_->ForceIntraFrame(true);
    SSourcePicture pic{};
    pic.iColorFormat = videoFormatI420;
    pic.iPicWidth = p.width;
    pic.iPicHeight = p.height;
    pic.iStride[0] = p.width;
    pic.iStride[1] = pic.iStride[2] = p.width / 2;
    pic.pData[0] = const_cast<std::uint8_t*>(p.y());
    pic.pData[1] = const_cast<std::uint8_t*>(p.u());
    pic.pData[2] = const_cast<std::uint8_t*>(p.v());
    pic.uiTimeStamp = (long long)(double(frames_++) * 1000.0 / settings_.fps);
    SFrameBSInfo info{};
    if (enc_->EncodeFrame(&pic, &info) != cmResultSuccess) return error{"h264: the encoder failed"};
    out.clear();
    for (int l = 0; l < info.iLayerNum; ++l) {
      const SLayerBSInfo& layer = info.sLayerInfo[l];
      std::size_t bytes = 0;
      for (int n = 0; n < layer.iNalCount; ++n) bytes += std::size_t(layer.pNalLengthInByte[n]);
      out.insert(out.end(), layer.pBsBuf, layer.pBsBuf + bytes);
    }
    if (out.empty()) return error{"h264: the encoder gave no frame"};
    return info.eFrameType == videoFrameTypeIDR || info.eFrameType == videoFrameTypeI;
  }

  void set_bitrate(int kbps) override {
    settings_.bitrate_kbps = kbps;
    SBitrateInfo b{};
    b.iLayer = SPATIAL_LAYER_ALL;
    b.iBitrate = kbps * 1000;
    enc_->SetOption(ENCODER_OPTION_BITRATE, &b);
  }
  const video_settings& settings() const override { return settings_; }

 private:
  ISVCEncoder* enc_;
  video_settings settings_;
  long long frames_ = 0;
};

class openh264_decoder final : public video_decoder {
 public:
  explicit openh264_decoder(ISVCDecoder* d) : dec_(d) {}
  ~openh264_decoder() override {
    dec_->Uninitialize();
    WelsDestroyDecoder(dec_);
  }

  result<bool> decode(std::span<const std::uint8_t> frame, yuv_picture& out) override {
    unsigned char* planes[3] = {};
    SBufferInfo info{};
    const DECODING_STATE st = dec_->DecodeFrameNoDelay(frame.data(), int(frame.size()), planes, &info);
    if (st != dsErrorFree)
      return error{"h264: the frame did not decode (state " + std::to_string(int(st)) + ")"};
    if (info.iBufferStatus != 1) return false;
    const auto& b = info.UsrData.sSystemBuffer;
    out.resize(b.iWidth, b.iHeight);
    const auto copy = [](const unsigned char* src, int stride, std::uint8_t* dst, int w, int h) {
      for (int y = 0; y < h; ++y)
        std::memcpy(dst + std::size_t(y) * std::size_t(w), src + std::size_t(y) * std::size_t(stride),
                    std::size_t(w));
    };
    copy(planes[0], b.iStride[0], out.y(), b.iWidth, b.iHeight);
    copy(planes[1], b.iStride[1], out.u(), b.iWidth / 2, b.iHeight / 2);
    copy(planes[2], b.iStride[1], out.v(), b.iWidth / 2, b.iHeight / 2);
    return true;
  }

 private:
  ISVCDecoder* dec_;
};

}  // namespace

result<std::unique_ptr<video_encoder>> make_openh264_encoder(const video_settings& s) {
  ISVCEncoder* e = nullptr;
  if (WelsCreateSVCEncoder(&e) != 0 || !e) return error{"h264: no encoder could be made"};
  int quiet = WELS_LOG_ERROR;  // its warnings about our settings would fill the log
  e->SetOption(ENCODER_OPTION_TRACE_LEVEL, &quiet);
  SEncParamExt p{};
  e->GetDefaultParams(&p);
  p.iUsageType = CAMERA_VIDEO_REAL_TIME;
  p.iPicWidth = s.width;
  p.iPicHeight = s.height;
  p.iTargetBitrate = s.bitrate_kbps * 1000;
  p.iMaxBitrate = UNSPECIFIED_BIT_RATE;
  p.iRCMode = RC_BITRATE_MODE;
  p.fMaxFrameRate = float(s.fps);
  p.iTemporalLayerNum = 1;
  p.iSpatialLayerNum = 1;
  p.uiIntraPeriod = 0;  // keyframes only when asked
  p.iNumRefFrame = 1;
  p.iEntropyCodingModeFlag = 0;
  p.bEnableFrameSkip = false;  // a frame given is a frame sent
  p.iMultipleThreadIdc = 1;
  p.iComplexityMode = LOW_COMPLEXITY;
  p.bEnableDenoise = false;
  p.bEnableBackgroundDetection = false;
  p.bEnableAdaptiveQuant = false;
  p.bEnableSceneChangeDetect = false;  // no keyframe of its own on a fast turn
  p.bEnableLongTermReference = false;
  p.eSpsPpsIdStrategy = CONSTANT_ID;
  p.bPrefixNalAddingCtrl = false;
  SSpatialLayerConfig& layer = p.sSpatialLayers[0];
  layer.iVideoWidth = s.width;
  layer.iVideoHeight = s.height;
  layer.fFrameRate = float(s.fps);
  layer.iSpatialBitrate = p.iTargetBitrate;
  layer.iMaxSpatialBitrate = UNSPECIFIED_BIT_RATE;
  layer.uiProfileIdc = PRO_BASELINE;
  layer.sSliceArgument.uiSliceMode = SM_SINGLE_SLICE;
  if (e->InitializeExt(&p) != cmResultSuccess) {
    WelsDestroySVCEncoder(e);
    return error{"h264: the encoder refused its settings"};
  }
  int format = videoFormatI420;
  e->SetOption(ENCODER_OPTION_DATAFORMAT, &format);
  return std::unique_ptr<video_encoder>(new openh264_encoder(e, s));
}

result<std::unique_ptr<video_decoder>> make_openh264_decoder() {
  ISVCDecoder* d = nullptr;
  if (WelsCreateDecoder(&d) != 0 || !d) return error{"h264: no decoder could be made"};
  int quiet = WELS_LOG_ERROR;
  d->SetOption(DECODER_OPTION_TRACE_LEVEL, &quiet);
  SDecodingParam p{};
  p.sVideoProperty.eVideoBsType = VIDEO_BITSTREAM_AVC;
  if (d->Initialize(&p) != cmResultSuccess) {
    WelsDestroyDecoder(d);
    return error{"h264: the decoder refused its settings"};
  }
  return std::unique_ptr<video_decoder>(new openh264_decoder(d));
}

}  // namespace roomcast::render
