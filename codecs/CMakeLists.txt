# The codecs: rendered pictures to bytes. H.264 (OpenH264) and VP8 (libvpx)
# behind one video encoder interface, RGBA to I420 (libyuv), and the PNG and
# JPEG encoders. It sees the renderer only for its image type.
#
# The namespace stays roomcast::render: these functions work on render::image
# and were render:: before they had a folder of their own, and the include
# path ("codecs/...") already says which layer a name comes from.
add_library(roomcast_codecs STATIC
  image_encoders.cpp
  openh264_codec.cpp
  video_codec.cpp
  vpx_codec.cpp
  yuv.cpp
)
roomcast_include_root(roomcast_codecs codecs)
target_link_libraries(roomcast_codecs
  PUBLIC roomcast_renderer
  PRIVATE PNG::PNG PkgConfig::TURBOJPEG PkgConfig::OPENH264 PkgConfig::VPX roomcast_libyuv)
