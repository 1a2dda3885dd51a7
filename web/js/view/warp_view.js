// Draws a frame re-projected for the current camera (warp.js), on a WebGL
// canvas laid over the view while the two cameras differ; hidden otherwise,
// so the view canvas under it shows the frame as it came. The frame is a
// copy of the view canvas in a texture, taken by upload() (which may cost
// milliseconds in a browser without a GPU). Where WebGL is not there,
// `available` is false and nothing is ever drawn: the page shows the frames
// unwarped.

const VERTEX = `
attribute vec2 corner;
varying vec2 ndc;
void main() {
  ndc = corner;
  gl_Position = vec4(corner, 0.0, 1.0);
}`;

// For each pixel of the current view, the frame's pixel that shows the same
// ray (warp.js warpMatrix); rays the frame does not hold get the background.
const FRAGMENT = `
precision highp float;
varying vec2 ndc;
uniform mat3 warp;
uniform sampler2D picture;
uniform vec3 background;
void main() {
  vec3 h = warp * vec3(ndc, 1.0);
  if (h.z <= 1e-6) { gl_FragColor = vec4(background, 1.0); return; }
  vec2 uv = vec2(h.x / h.z + 1.0, 1.0 - h.y / h.z) * 0.5;
  if (uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0) {
    gl_FragColor = vec4(background, 1.0);
    return;
  }
  gl_FragColor = vec4(texture2D(picture, uv).rgb, 1.0);
}`;

function compile(gl, type, source) {
  const s = gl.createShader(type);
  gl.shaderSource(s, source);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s) || 'shader');
  return s;
}

function program(gl) {
  const p = gl.createProgram();
  gl.attachShader(p, compile(gl, gl.VERTEX_SHADER, VERTEX));
  gl.attachShader(p, compile(gl, gl.FRAGMENT_SHADER, FRAGMENT));
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p) || 'program');
  return p;
}

// '#rrggbb' as [r, g, b] in 0..1; a grey for anything else.
export function rgbOf(hex) {
  const m = /^#([0-9a-f]{6})$/i.exec(hex || '');
  if (!m) return [0.125, 0.14, 0.16];
  const n = parseInt(m[1], 16);
  return [(n >> 16) / 255, ((n >> 8) & 255) / 255, (n & 255) / 255];
}

export class WarpView {
  // canvas: the overlay, as large on the page as `source`, the view canvas
  // whose picture is warped.
  constructor({ canvas, source }) {
    this.canvas_ = canvas;
    this.source_ = source;
    this.gl_ = null;
    this.picture_ = null; // what the texture holds: the frame's {camera, width, height}
    this.shown_ = false;
    try {
      this.setUp_();
    } catch (e) {
      console.warn('roomcast: no WebGL for turning ahead of the frames', e);
      this.gl_ = null;
    }
    canvas.addEventListener('webglcontextlost', (e) => {
      e.preventDefault();
      this.gl_ = null;
      this.picture_ = null;
      this.hide();
    });
  }

  get available() { return this.gl_ !== null; }

  get shown() { return this.shown_; }

  // The frame the texture holds ({camera, width, height}), or null.
  get picture() { return this.picture_; }

  setUp_() {
    const opts = { alpha: false, antialias: false, depth: false, premultipliedAlpha: false };
    const gl = this.canvas_.getContext('webgl2', opts) || this.canvas_.getContext('webgl', opts);
    if (!gl) throw new Error('no WebGL context');
    const p = program(gl);
    gl.useProgram(p);
    const buffer = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 1, -1, -1, 1, 1, 1]), gl.STATIC_DRAW);
    const corner = gl.getAttribLocation(p, 'corner');
    gl.enableVertexAttribArray(corner);
    gl.vertexAttribPointer(corner, 2, gl.FLOAT, false, 0, 0);
    const texture = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, texture);
    // Any size (WebGL 1 mips and repeats powers of two only).
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
    this.warp_ = gl.getUniformLocation(p, 'warp');
    this.background_ = gl.getUniformLocation(p, 'background');
    this.gl_ = gl;
    // A renderer without a GPU shades and composites every pixel on the
    // CPU: it draws the warp at half the size (the browser scales it up).
    const info = gl.getExtension('WEBGL_debug_renderer_info');
    const renderer = info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
    this.scale_ = /swiftshader|llvmpipe|software/i.test(String(renderer)) ? 0.5 : 1;
    // A first draw, unseen, so the first turn does not wait for the driver
    // to build its pipeline (tens of milliseconds in software).
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, 1, 1, 0, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
    gl.uniformMatrix3fv(this.warp_, false, [1, 0, 0, 0, 1, 0, 0, 0, 1]);
    gl.drawArrays(gl.TRIANGLE_STRIP, 0, 4);
  }

  // Copies the view canvas into the texture; `frame` ({camera, width,
  // height}) is the frame it shows.
  upload(frame) {
    const gl = this.gl_;
    const src = this.source_;
    if (!gl || !src.width || !src.height) return;
    this.fit_();
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, src);
    this.picture_ = frame;
  }

  // The drawing buffer at the view's size; a new size costs a new buffer,
  // better paid here than on the first display frame of a turn.
  fit_() {
    const w = Math.max(1, Math.round(this.source_.width * this.scale_));
    const h = Math.max(1, Math.round(this.source_.height * this.scale_));
    if (this.canvas_.width !== w || this.canvas_.height !== h) {
      this.canvas_.width = w;
      this.canvas_.height = h;
    }
  }

  // Shows the texture's frame through h (warp.js warpMatrix, rows) over a
  // background colour (r, g, b in 0..1), at the view canvas's size (half
  // of it without a GPU). False when it cannot.
  draw(h, background) {
    const gl = this.gl_;
    const src = this.source_;
    if (!gl || !this.picture_ || !src.width || !src.height) return false;
    this.fit_();
    gl.viewport(0, 0, this.canvas_.width, this.canvas_.height);
    // uniformMatrix3fv takes columns.
    gl.uniformMatrix3fv(this.warp_, false, [0, 1, 2].flatMap((j) => [h[0][j], h[1][j], h[2][j]]));
    gl.uniform3fv(this.background_, background);
    gl.drawArrays(gl.TRIANGLE_STRIP, 0, 4);
    if (!this.shown_) {
      this.canvas_.classList.add('shown');
      this.shown_ = true;
    }
    return true;
  }

  hide() {
    if (!this.shown_) return;
    this.canvas_.classList.remove('shown');
    this.shown_ = false;
  }
}
