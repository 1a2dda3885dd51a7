// The canvas that shows the server's frames, for the page's lifetime: it
// parses RCF1 frames, decodes and draws the newest, acks every frame, and
// keeps the server's view size in step with the canvas's size on the page
// (the whole window in walk mode, what the panel leaves in constructor mode).
// H.264 frames go to the video pipe (video.js), which decodes every one.

import { FORMAT_H264, VideoPipe } from './video.js';

// Version 1 of the header; version 2 (asked for in hello.frame_header) says
// its own size in bytes 18..19 and adds the camera (docs/protocol.md "Frames").
export const HEADER_BYTES = 28;
export const CAMERA_HEADER_BYTES = 52;
const MAGIC = 0x31464352; // "RCF1" read as a little-endian u32
const FORMATS = { 1: 'image/jpeg', 2: 'image/png' };

// Larger views cost the server render time for little gain on the page.
const MAX_VIEW = { width: 1920, height: 1080 };
const PROTOCOL_MIN = 16;
const PROTOCOL_MAX = { width: 3840, height: 2160 };
const RESIZE_DEBOUNCE_MS = 200;

// The header of one frame, or null when the bytes are not an RCF1 frame.
// `size` is where the image starts; `camera` ({position, yaw, pitch, fov})
// is the camera the frame was rendered from, null in a version-1 header. A
// later version's longer header is read for what this page knows of it.
export function parseHeader(buffer) {
  if (buffer.byteLength < HEADER_BYTES) return null;
  const v = new DataView(buffer);
  if (v.getUint32(0, true) !== MAGIC) return null;
  const size = v.getUint16(18, true) || HEADER_BYTES;
  if (size !== HEADER_BYTES && (size < CAMERA_HEADER_BYTES || size > buffer.byteLength)) return null;
  const f32 = (at) => v.getFloat32(at, true);
  let camera = size >= CAMERA_HEADER_BYTES
    ? { position: [f32(28), f32(32), f32(36)], yaw: f32(40), pitch: f32(44), fov: f32(48) }
    : null;
  // A camera that is no camera is not used (the frame is shown unwarped).
  if (camera && !([...camera.position, camera.yaw, camera.pitch, camera.fov].every(Number.isFinite)
    && camera.fov > 0 && camera.fov < 180)) camera = null;
  return {
    size,
    camera,
    frame: v.getUint32(4, true),
    seq: v.getUint32(8, true),
    width: v.getUint16(12, true),
    height: v.getUint16(14, true),
    format: v.getUint8(16),
    keyframe: (v.getUint8(17) & 1) === 1,
    renderUs: v.getUint32(20, true),
    encodeUs: v.getUint32(24, true),
  };
}

// The view size for the window: device pixels, scaled down to fit in
// MAX_VIEW with the window's aspect, within the protocol's bounds.
export function viewSizeFor(cssWidth, cssHeight, dpr) {
  let w = Math.max(1, cssWidth * (dpr || 1));
  let h = Math.max(1, cssHeight * (dpr || 1));
  const scale = Math.min(1, MAX_VIEW.width / w, MAX_VIEW.height / h);
  w = Math.round(w * scale);
  h = Math.round(h * scale);
  const clamp = (v, max) => Math.min(max, Math.max(PROTOCOL_MIN, v));
  return { width: clamp(w, PROTOCOL_MAX.width), height: clamp(h, PROTOCOL_MAX.height) };
}

// The view size for the canvas as laid out now (the window's, before
// layout gives the canvas a size).
export function currentViewSize(canvas) {
  const w = canvas?.clientWidth || window.innerWidth;
  const h = canvas?.clientHeight || window.innerHeight;
  return viewSizeFor(w, h, window.devicePixelRatio);
}

// Events: drawn [{header, receivedAt}] after a frame is on the canvas;
//         resized [{width, height}] when the view size to ask for changed.
export class Viewer extends EventTarget {
  // ack(frameNumber, generation, heldMs) acks one frame on the connection it
  // came on, held heldMs since it came;
  // requestKeyframe() asks for a keyframe after a video decode error.
  constructor({ canvas, ack, requestKeyframe }) {
    super();
    this.canvas_ = canvas;
    this.ctx_ = canvas.getContext('2d', { alpha: false });
    // An opaque canvas starts black; until the first frame show the page's
    // background instead.
    this.ctx_.fillStyle = getComputedStyle(document.body).backgroundColor;
    this.ctx_.fillRect(0, 0, canvas.width, canvas.height);
    this.ack_ = ack;
    this.decoding_ = false;
    this.pending_ = null; // the newest frame received while decoding
    this.framesDrawn = 0;
    this.framesSkipped = 0;
    this.decodeErrors = 0;
    this.lastHeader = null;
    this.viewSize_ = currentViewSize(canvas);
    this.resizeTimer_ = null;
    this.video_ = new VideoPipe({
      draw: (vf, item) => {
        this.draw_(vf, vf.displayWidth, vf.displayHeight);
        this.shown_(item);
      },
      done: (item) => this.ackItem_(item),
      failed: () => {
        this.decodeErrors += 1;
        requestKeyframe?.();
      },
    });
  }

  get videoErrors() { return this.video_.errors; }

  get viewSize() { return this.viewSize_; }

  start() {
    const later = () => {
      clearTimeout(this.resizeTimer_);
      this.resizeTimer_ = setTimeout(() => this.checkSize_(), RESIZE_DEBOUNCE_MS);
    };
    // The canvas changes size with the window and when the panel opens or
    // closes; the window's resize also covers a change of device pixels.
    new ResizeObserver(later).observe(this.canvas_);
    window.addEventListener('resize', later);
  }

  checkSize_() {
    const size = currentViewSize(this.canvas_);
    if (size.width === this.viewSize_.width && size.height === this.viewSize_.height) return;
    this.viewSize_ = size;
    this.dispatchEvent(new CustomEvent('resized', { detail: size }));
  }

  // Takes one binary message. Frames that arrive while one is decoding wait
  // in a one-frame slot; a newer one replaces it, and the replaced frame is
  // acked at once so the server's window of un-acked frames keeps moving.
  receive(buffer, generation) {
    const header = parseHeader(buffer);
    if (!header) {
      console.warn('roomcast: binary message is not an RCF1 frame');
      return;
    }
    const item = { header, buffer, generation, receivedAt: performance.now() };
    if (header.format === FORMAT_H264) {
      this.video_.push(item, new Uint8Array(buffer, header.size));
      return;
    }
    if (this.decoding_) {
      if (this.pending_) {
        this.framesSkipped += 1;
        this.ackItem_(this.pending_);
      }
      this.pending_ = item;
      return;
    }
    this.decode_(item);
  }

  // Frames still waiting belong to a closed socket: drop them unacked.
  reset() {
    this.pending_ = null;
    this.video_.reset();
  }

  async decode_(item) {
    this.decoding_ = true;
    const { header, buffer } = item;
    try {
      const type = FORMATS[header.format] || 'image/jpeg';
      const bytes = new Uint8Array(buffer);
      const bitmap = await createImageBitmap(new Blob([bytes.subarray(header.size)], { type }));
      this.draw_(bitmap, bitmap.width, bitmap.height);
      bitmap.close();
      this.shown_(item);
    } catch (e) {
      this.decodeErrors += 1;
      console.warn('roomcast: could not decode frame', header.frame, e);
    }
    this.ackItem_(item);
    this.decoding_ = false;
    const next = this.pending_;
    this.pending_ = null;
    if (next) this.decode_(next);
  }

  // Acks a frame with how long it was held here (decoding, drawing, waiting
  // for either), which the server takes off the round trip it measures.
  ackItem_(item) {
    this.ack_(item.header.frame, item.generation, performance.now() - item.receivedAt);
  }

  shown_(item) {
    this.framesDrawn += 1;
    this.lastHeader = item.header;
    this.dispatchEvent(new CustomEvent('drawn', { detail: item }));
  }

  draw_(picture, width, height) {
    const c = this.canvas_;
    if (c.width !== width || c.height !== height) {
      c.width = width;
      c.height = height;
    }
    this.ctx_.drawImage(picture, 0, 0);
  }
}
