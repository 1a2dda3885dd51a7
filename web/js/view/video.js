// The video stream (docs/protocol.md "Video"): whether this browser can
// decode it, and a WebCodecs VideoDecoder that draws each frame in order.
// Every video frame must reach the decoder (each refers to the one before),
// so unlike JPEG frames none is skipped; after a decode error the page asks
// for a keyframe and drops frames until it comes.

// Constrained baseline, level 4.0: what the server's OpenH264 encoder sends,
// up to 1920x1080.
export const H264_CODEC = 'avc1.42E028';
export const FORMAT_H264 = 3;
// The header's format byte, by name.
export const FORMAT_NAMES = { 1: 'jpeg', 2: 'png', 3: 'h264' };

// The formats for hello: ['h264', 'jpeg'] when VideoDecoder takes H.264,
// else ['jpeg']. `?format=jpeg` in the page's address asks for JPEG;
// `?format=h264` keeps video (main.js says so in a view message).
export async function videoFormats(params) {
  if (params?.get('format') === 'jpeg') return ['jpeg'];
  if (typeof window.VideoDecoder !== 'function') return ['jpeg'];
  try {
    const { supported } = await window.VideoDecoder.isConfigSupported({
      codec: H264_CODEC, optimizeForLatency: true,
    });
    return supported ? ['h264', 'jpeg'] : ['jpeg'];
  } catch (e) {
    return ['jpeg'];
  }
}

// At most this many frames wait in the decoder for their picture; beyond,
// the server is far ahead of the page and frames are acked as they come.
const MAX_IN_DECODER = 8;

export class VideoPipe {
  // draw(videoFrame, item) draws and closes nothing; done(item) acks it;
  // failed() asks the server for a keyframe.
  constructor({ draw, done, failed }) {
    this.draw_ = draw;
    this.done_ = done;
    this.failed_ = failed;
    this.decoder_ = null;
    this.waiting_ = new Map(); // frame number -> item, in decode order
    this.needKey_ = true;
    this.errors = 0;
  }

  // Takes one H.264 frame (item: {header, buffer, generation, receivedAt}).
  push(item, bytes) {
    const { header } = item;
    if (this.needKey_ && !header.keyframe) {
      this.done_(item); // acked, so the server's window keeps moving
      return;
    }
    if (!this.decoder_) this.open_();
    this.needKey_ = false;
    this.waiting_.set(header.frame, item);
    try {
      this.decoder_.decode(new window.EncodedVideoChunk({
        type: header.keyframe ? 'key' : 'delta', timestamp: header.frame, data: bytes,
      }));
    } catch (e) {
      this.fail_(e);
    }
    // A decoder that holds frames back must not hold the server's window.
    while (this.waiting_.size > MAX_IN_DECODER) {
      const [frame, old] = this.waiting_.entries().next().value;
      this.waiting_.delete(frame);
      this.done_(old);
    }
  }

  // The socket closed: the next connection's stream starts with a keyframe.
  reset() {
    this.close_();
    this.needKey_ = true;
  }

  open_() {
    this.decoder_ = new window.VideoDecoder({
      output: (vf) => this.output_(vf),
      error: (e) => this.fail_(e),
    });
    this.decoder_.configure({ codec: H264_CODEC, optimizeForLatency: true });
  }

  output_(vf) {
    const item = this.waiting_.get(vf.timestamp);
    this.waiting_.delete(vf.timestamp);
    try {
      if (item) this.draw_(vf, item);
    } finally {
      vf.close();
    }
    if (item) this.done_(item);
  }

  fail_(e) {
    if (this.needKey_) return;
    this.errors += 1;
    console.warn('roomcast: video frame did not decode; asking for a keyframe', e);
    this.close_();
    this.needKey_ = true;
    this.failed_();
  }

  close_() {
    const decoder = this.decoder_;
    this.decoder_ = null;
    if (decoder && decoder.state !== 'closed') decoder.close();
    for (const item of this.waiting_.values()) this.done_(item);
    this.waiting_.clear();
  }
}
