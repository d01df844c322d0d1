// SPDX-License-Identifier: Apache-2.0
#include "render/gl_renderer.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl3.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace bimproj::render {

struct GlState {
  EGLDisplay dpy = EGL_NO_DISPLAY;
  EGLContext ctx = EGL_NO_CONTEXT;
  GLuint prog_item = 0, prog_depth = 0, prog_remap = 0;
  GLint u_item_mvp = -1, u_item_eye = -1, u_item_lift = -1, u_item_half_vp = -1, u_item_min_px = -1, u_item_value = -1,
        u_item_background = -1, u_depth_mvp = -1;
  GLint u_remap_img = -1;
  GLuint vao_item = 0, vbo_item = 0, vao_mesh = 0, vbo_mesh = 0, ibo_mesh = 0;
  GLuint vao_warp = 0, vbo_warp = 0, ibo_warp = 0;
  GLsizei warp_indices = 0;
  int cells_u = 0, cells_v = 0, step = kRemapStepPx;
  std::vector<char> cell_valid, cell_used;
  std::vector<uint32_t> cell_indices;
  std::vector<Eigen::Vector3d> quad_corners;  // 4 per stroke quad, relative to origin (CPU cell culling)
  GLsizei mesh_indices = 0;
  struct Range {
    uint32_t item;
    GLint first;
    GLsizei count;
  };
  std::vector<Range> ranges;
  std::vector<std::array<int, 4>> rects;  // scissor rectangles of the occluder pass (x, y, w, h) [px]
  size_t quads = 0;
  GLuint fbo_ideal = 0, tex_ideal = 0, rb_depth = 0, fbo_out = 0, rb_out = 0;
  bool distorted = false;
  bool vertex_distort = false;  // distortion in the vertex shader, one pass (else the remap pass)
  float r2max = 0;              // largest normalised r^2 the output image needs (with a margin)
  GLint u_item_clip[7] = {-1, -1, -1, -1, -1, -1, -1}, u_depth_clip[7] = {-1, -1, -1, -1, -1, -1, -1};
  std::vector<Eigen::Vector3d> mesh_local;            // occluder vertices relative to origin (CPU clipping)
  GLuint vao_clip = 0, vbo_clip = 0;                  // per-frame clipped, tessellated occluder (vertex_distort)
  const std::vector<uint32_t>* mesh_t_ref = nullptr;  // the renderer's triangles
  std::vector<float> clip_soup;                       // projector frame [m], 3 floats per vertex
  std::vector<std::array<GLint, 2>> clip_ranges;      // per item rectangle: first vertex, count
  int rw = 0, rh = 0;                                 // ideal image size [px]
  double rfx = 0, rfy = 0, rcx = 0, rcy = 0;          // ideal camera
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::vector<uint8_t> scratch;
};

namespace {

// Per-vertex distortion: longest straight piece of a stroke and longest edge of an occluder
// sub-triangle [ideal px] (a stroke piece is 13-20 px at the sim projector's 2.5-3.7 mm per pixel).
constexpr double kStrokePiece = 0.05, kMeshPiecePx = 32.0;
// Near and far planes of the projector's depth range [m]: closer than any focus distance,
// farther than any room. A point nearer than kNearM has no pixel (the CPU culling and
// clipping use the same plane as the GPU's).
constexpr double kNearM = 0.05, kFarM = 500.0;
// vertex_distort_radius: samples per side of the image border, margin on the largest r^2
// (1.05^2: 5 % in radius), steps of the monotonicity check, and the smallest slope
// d(r_d)/dr the lens may have inside the image before the vertex path is refused.
constexpr int kBorderSamples = 32;
constexpr double kR2Margin = 1.1025;
constexpr int kMonotoneSteps = 1000;
constexpr double kMinRadialSlope = 0.05;
// A pixel coordinate beyond this is off any image [px] (and keeps the int conversions defined).
constexpr double kOffImagePx = 1e6;
// used_cells: quads sampled every kCellSamplePx ideal pixels, at most kMaxCellSamples per side;
// every cell within kCellReachPx of a sample kept (half the spacing along a diagonal, 5.7,
// plus the bilinear footprint).
constexpr double kCellSamplePx = 8.0, kCellReachPx = 7.0;
constexpr int kMaxCellSamples = 4096;
// item_rects: beyond the widened half line, one pixel of anti-aliasing ramp and one of rounding [px].
constexpr int kRectSlackPx = 2;
// occluder_pieces: margin around an item rectangle [px], samples per side of its border, and
// the cap on the splits per side of one occluder triangle.
constexpr double kRectMarginPx = 2.0;
constexpr int kRectBorderSamples = 8;
constexpr int kMaxTriangleSplits = 256;
// The occluder's depth pushed back (glPolygonOffset factor, units) so marks lying on the very
// surface win the depth test.
constexpr GLfloat kOccluderOffsetFactor = 1.0f, kOccluderOffsetUnits = 4.0f;

std::string hex(unsigned v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%04X", v);
  return b;
}

Error egl_fail(const std::string& what) {
  return make_error(BIMPROJ_E_UNSUPPORTED, what + " failed (EGL error " + hex(eglGetError()) + ")");
}

Error gl_check(const char* what) {
  const GLenum e = glGetError();
  if (e == GL_NO_ERROR) return Error::ok();
  GLenum more;
  while ((more = glGetError()) != GL_NO_ERROR) (void)more;  // drain, so the next call starts clean
  return make_error(BIMPROJ_E_INTERNAL, std::string(what) + ": GL error " + hex(e));
}

bool has_ext(const char* list, const char* name) {
  if (!list) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)); p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

// Makes the renderer's context current for the duration of one call and puts back whatever
// the caller had (the daemon may have its own context on the same thread).
class Current {
 public:
  explicit Current(const GlState& s) : s_(s) {
    prev_api_ = eglQueryAPI();
    eglBindAPI(EGL_OPENGL_ES_API);
    prev_dpy_ = eglGetCurrentDisplay();
    prev_ctx_ = eglGetCurrentContext();
    prev_draw_ = eglGetCurrentSurface(EGL_DRAW);
    prev_read_ = eglGetCurrentSurface(EGL_READ);
    ok_ = prev_ctx_ == s.ctx || eglMakeCurrent(s.dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, s.ctx) == EGL_TRUE;
  }
  ~Current() {
    if (prev_ctx_ != EGL_NO_CONTEXT && prev_ctx_ != s_.ctx)
      eglMakeCurrent(prev_dpy_, prev_draw_, prev_read_, prev_ctx_);
    if (prev_api_ != EGL_OPENGL_ES_API && prev_api_ != EGL_NONE) eglBindAPI(prev_api_);
  }
  bool ok() const { return ok_; }

 private:
  const GlState& s_;
  EGLenum prev_api_;
  EGLDisplay prev_dpy_;
  EGLContext prev_ctx_;
  EGLSurface prev_draw_, prev_read_;
  bool ok_ = false;
};

Error compile(GLenum type, const char* src, GLuint* out) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024] = {0};
    glGetShaderInfoLog(s, sizeof log - 1, nullptr, log);
    glDeleteShader(s);
    return make_error(BIMPROJ_E_INTERNAL, std::string("shader compile: ") + log);
  }
  *out = s;
  return Error::ok();
}

Error program(const char* vs, const char* fs, GLuint* out, const char* vs_prefix = nullptr) {
  GLuint v = 0, f = 0;
  const std::string vsrc = vs_prefix ? std::string(vs_prefix) + vs : std::string(vs);
  if (auto e = compile(GL_VERTEX_SHADER, vsrc.c_str(), &v)) return e;
  if (auto e = compile(GL_FRAGMENT_SHADER, fs, &f)) {
    glDeleteShader(v);
    return e;
  }
  GLuint p = glCreateProgram();
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[1024] = {0};
    glGetProgramInfoLog(p, sizeof log - 1, nullptr, log);
    glDeleteProgram(p);
    return make_error(BIMPROJ_E_INTERNAL, std::string("shader link: ") + log);
  }
  *out = p;
  return Error::ok();
}

// Projection to clip space. Ideal lens: u_mvp. Distorted lens (DISTORT): the vertex goes to
// its exact distorted pixel, as cv::projectPoints (k1 k2 p1 p2 k3 on the normalised
// coordinates), with w = its camera depth so that varyings stay perspective-correct; straight
// pieces between vertices are chords, so strokes and occluder are tessellated finely enough.
// Beyond the largest radius the output image needs (u_r2max) the radial model is extended by
// scaling, so that a far-off vertex cannot fold back into the image.
const char* kClipGlsl = R"(
uniform mat4 u_mvp;
#ifdef DISTORT
uniform mat4 u_mv;
uniform vec4 u_K;      // fx fy cx cy
uniform vec4 u_d;      // k1 k2 p1 p2
uniform float u_k3;
uniform float u_r2max;
uniform vec2 u_size;   // W H
uniform vec2 u_depth;  // z_clip = u_depth.x * z + u_depth.y
// Nearer than this [m] a vertex is projected as a pinhole: x / z would blow up, and the vertex
// is clipped by the near plane anyway.
const float kPinholeBelowZ = 1e-3;
vec4 clip(vec3 p) {
  vec3 pc = (u_mv * vec4(p, 1.0)).xyz;
  vec2 U;  // pixel times depth
  if (pc.z > kPinholeBelowZ) {
    vec2 x = pc.xy / pc.z;
    float r2 = dot(x, x), sc = 1.0;
    if (r2 > u_r2max) {
      sc = sqrt(r2 / u_r2max);
      x /= sc;
      r2 = u_r2max;
    }
    float rad = 1.0 + r2 * (u_d.x + r2 * (u_d.y + r2 * u_k3));
    vec2 xd = x * rad + vec2(2.0 * u_d.z * x.x * x.y + u_d.w * (r2 + 2.0 * x.x * x.x),
                             u_d.z * (r2 + 2.0 * x.y * x.y) + 2.0 * u_d.w * x.x * x.y);
    U = (u_K.xy * xd * sc + u_K.zw) * pc.z;
  } else {
    U = u_K.xy * pc.xy + u_K.zw * pc.z;  // at or behind the projector: pinhole, clipped anyway
  }
  // +0.5: OpenCV pixel centres are integers, GL's half-integers.
  return vec4(2.0 * (U + 0.5 * pc.z) / u_size - pc.z, u_depth.x * pc.z + u_depth.y, pc.z);
}
#else
vec4 clip(vec3 p) { return u_mvp * vec4(p, 1.0); }
#endif
)";
const char* kItemVs = R"(
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_side;
layout(location = 3) in vec3 a_along;
layout(location = 4) in vec3 a_edge;  // side -1/+1, end -1/+1 (0 on inner joints), cap-extended length [half widths]
layout(location = 5) in float a_u;    // along the stroke from the cap at a [half widths]
uniform vec3 u_eye;
uniform float u_lift;
uniform vec2 u_half_viewport;
uniform float u_min_half_px;
// A screen-space half width below this has no direction to divide by [px].
const float kMinHalfPx = 1e-6;
// Widening and anti-aliasing room capped at this many half widths (a surface seen edge-on).
const float kMaxWiden = 64.0;
// The lift's 1/cos(incidence) capped at 1/kMinLiftCos = 20 (grazing surfaces).
const float kMinLiftCos = 0.05;
out float v_facing;
out float v_s;    // across the stroke [widened half widths]: its edges at -1 and +1
out float v_u;    // along it from the cap at a [half widths]: its caps at 0 and v_len
out float v_len;
void main() {
  // Constant width on the surface, but never under u_min_half_px * 2 pixels across: a line
  // thinner than a pixel would break into dashes under pixel-centre sampling (far throws).
  // The half width that counts is the side offset's distance from the stroke's centre line
  // on screen, not its length: an oblique surface shears the two apart.
  vec4 c0 = clip(a_pos), c1 = clip(a_pos + a_side), c2 = clip(a_pos + a_along);
  float k = 1.0, es = 0.0, ea = 0.0;
  if (c0.w > 0.0 && c1.w > 0.0 && c2.w > 0.0) {
    vec2 s0 = c0.xy / c0.w * u_half_viewport;
    vec2 ds = c1.xy / c1.w * u_half_viewport - s0, dt = c2.xy / c2.w * u_half_viewport - s0;
    float lt = length(dt), ls = length(ds), cr = abs(ds.x * dt.y - ds.y * dt.x);
    float px = lt > kMinHalfPx ? cr / lt : ls;  // half width across, on screen [px]
    float pa = ls > kMinHalfPx ? cr / ls : lt;  // half width along, normal to the cap on screen [px]
    // Capped: a surface seen edge-on would otherwise smear the line across it.
    if (u_min_half_px > 0.0 && px > kMinHalfPx) k = clamp(u_min_half_px / px, 1.0, kMaxWiden);
    // Room beyond every edge for the coverage ramp of the fragment shader: a pixel whose centre
    // is more than half a pixel outside has no coverage, 0.75 px leaves room for rounding.
    if (px > kMinHalfPx) es = min(1.0 / px, kMaxWiden);
    if (pa > kMinHalfPx) ea = min(1.0 / pa, kMaxWiden);
  }
  vec3 p = a_pos + a_side * (k + es) + a_along * (a_edge.y * ea);
  v_s = a_edge.x * (k + es) / k;
  v_u = a_u + a_edge.y * ea;
  v_len = a_edge.z;
  vec3 to_eye = u_eye - p;
  v_facing = dot(a_normal, to_eye);
  // Lift the mark off its surface so it wins the depth test against the occluder, but along
  // the ray to the projector, not the normal: that moves its depth and not its pixel (a lift
  // along the normal shifted off-axis corners by ~0.5 px). Scaled by 1/cos(incidence) so
  // the distance from the surface is u_lift at every angle.
  vec3 ray = normalize(to_eye);
  float c = max(dot(ray, a_normal), kMinLiftCos);
  gl_Position = clip(p + ray * (u_lift / c));
})";
// A mark on a surface turned away from the projector cannot be lit: drop it (the occluder
// would usually hide it, but the mesh may be missing or open).
// Anti-aliased: each pixel gets the fraction of it the stroke covers (a one-pixel box filter
// across and along the stroke, from the local coordinates' screen gradients), so an edge
// lands between pixels instead of on the nearest pixel centre: binary frames put every edge
// up to half a pixel off, 1.3-1.8 mm at the sim projector's 2.5-3.7 mm per pixel.
// Overlapping strokes (corners, the cross, glyphs) combine by GL_MAX, never add up.
const char* kItemFs = R"(#version 300 es
precision highp float;
in float v_facing;
in float v_s;
in float v_u;
in float v_len;
uniform float u_value;
uniform float u_background;
out vec4 o;
// A coordinate gradient below this is no ramp: the pixel is in or out.
const float kMinGradient = 1e-8;
float cover(float x, float g, float lo, float hi) {
  if (g < kMinGradient) return (x >= lo && x <= hi) ? 1.0 : 0.0;
  return clamp((min(x + 0.5 * g, hi) - max(x - 0.5 * g, lo)) / g, 0.0, 1.0);
}
void main() {
  if (v_facing <= 0.0) discard;
  float gs = length(vec2(dFdx(v_s), dFdy(v_s))), gu = length(vec2(dFdx(v_u), dFdy(v_u)));
  float cov = cover(v_s, gs, -1.0, 1.0) * cover(v_u, gu, 0.0, v_len);
  if (cov <= 0.0) discard;
  o = vec4(mix(u_background, u_value, cov), 0.0, 0.0, 1.0);
})";
const char* kDepthVs = R"(
layout(location = 0) in vec3 a_pos;
void main() { gl_Position = clip(a_pos); })";
const char* kDepthFs = R"(#version 300 es
precision mediump float;
out vec4 o;
void main() { o = vec4(0.0); })";
const char* kRemapVs = R"(#version 300 es
layout(location = 0) in vec2 a_ndc;
layout(location = 1) in vec2 a_uv;
out vec2 v_uv;
void main() {
  v_uv = a_uv;
  gl_Position = vec4(a_ndc, 0.0, 1.0);
})";
// Output pixel -> where its (distorted-lens) ray meets the ideal image, interpolated in the
// warp-mesh cell.
const char* kRemapFs = R"(#version 300 es
precision highp float;
in vec2 v_uv;
uniform mediump sampler2D u_img;
out vec4 o;
void main() { o = vec4(texture(u_img, v_uv).r, 0.0, 0.0, 1.0); })";

// OpenCV camera (x right, y down, z forward) to GL clip space. Not flipped vertically: GL row
// j holds image row v = j, so glReadPixels returns the top row first with no copy.
Eigen::Matrix4d projection(double fx, double fy, double cx, double cy, int W, int H) {
  const double n = kNearM, f = kFarM;
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2.0 * fx / W;
  P(0, 2) = 2.0 * (cx + 0.5) / W - 1.0;  // +0.5: OpenCV pixel centres are integers, GL's half-integers
  P(1, 1) = 2.0 * fy / H;
  P(1, 2) = 2.0 * (cy + 0.5) / H - 1.0;
  P(2, 2) = (f + n) / (f - n);
  P(2, 3) = -2.0 * f * n / (f - n);
  P(3, 2) = 1.0;
  return P;
}

// The largest normalised r^2 any output pixel's ray has (undistorted image border, 5 % margin),
// and whether the lens is monotone out to it (the vertex shader's model must not fold over
// inside the image). False: use the remap pass.
bool vertex_distort_radius(const Lens& l, float* r2max) {
  double m = 0;
  const int N = kBorderSamples;
  for (int i = 0; i <= N; ++i)
    for (int side = 0; side < 4; ++side) {
      const double f = static_cast<double>(i) / N;
      double u = side < 2 ? -0.5 + f * l.width : (side == 2 ? -0.5 : l.width - 0.5);
      double v = side < 2 ? (side == 0 ? -0.5 : l.height - 0.5) : -0.5 + f * l.height;
      double x, y;
      if (!undistort(l, (u - l.cx) / l.fx, (v - l.cy) / l.fy, &x, &y)) return false;
      m = std::max(m, x * x + y * y);
    }
  m *= kR2Margin;
  // Radial monotonicity up to the limit: d/dr (r (1 + k1 r^2 + k2 r^4 + k3 r^6)) > 0.
  for (int i = 0; i <= kMonotoneSteps; ++i) {
    const double r2 = m * i / static_cast<double>(kMonotoneSteps);
    if (1 + 3 * l.dist[0] * r2 + 5 * l.dist[1] * r2 * r2 + 7 * l.dist[4] * r2 * r2 * r2 <= kMinRadialSlope)
      return false;
  }
  *r2max = static_cast<float>(m);
  return true;
}

void set_clip_uniforms(const GlState& s, const GLint* loc, const Lens& l, const Eigen::Matrix4f& mv) {
  if (!s.vertex_distort) return;
  const double n = kNearM, f = kFarM;  // as projection()
  glUniformMatrix4fv(loc[0], 1, GL_FALSE, mv.data());
  glUniform4f(loc[1], static_cast<float>(l.fx), static_cast<float>(l.fy), static_cast<float>(l.cx),
              static_cast<float>(l.cy));
  glUniform4f(loc[2], static_cast<float>(l.dist[0]), static_cast<float>(l.dist[1]), static_cast<float>(l.dist[2]),
              static_cast<float>(l.dist[3]));
  glUniform1f(loc[3], static_cast<float>(l.dist[4]));
  glUniform1f(loc[4], s.r2max);
  glUniform2f(loc[5], static_cast<float>(l.width), static_cast<float>(l.height));
  glUniform2f(loc[6], static_cast<float>((f + n) / (f - n)), static_cast<float>(-2.0 * f * n / (f - n)));
}

// Pixel of a projector-frame point: distorted when the renderer distorts per vertex.
bool to_pixel(const GlState& s, const Lens& l, const Eigen::Vector3d& pc, double* u, double* v) {
  if (pc.z() < kNearM) return false;
  double x = pc.x() / pc.z(), y = pc.y() / pc.z();
  if (s.vertex_distort) {
    const double r2 = x * x + y * y;
    double sc = 1.0;
    if (r2 > s.r2max) {
      sc = std::sqrt(r2 / s.r2max);
      x /= sc, y /= sc;
    }
    double xd, yd;
    distort(l, x, y, &xd, &yd);
    x = xd * sc, y = yd * sc;
  }
  *u = s.rfx * x + s.rcx;
  *v = s.rfy * y + s.rcy;
  return true;
}
}  // namespace

namespace {

// Deletes the GL objects and the context (shared by the destructor and a failed open).
void release(std::unique_ptr<GlState>& st) {
  if (!st) return;
  GlState& s = *st;
  {
    Current cur(s);
    if (cur.ok()) {
      const GLuint progs[3] = {s.prog_item, s.prog_depth, s.prog_remap};
      for (GLuint p : progs)
        if (p) glDeleteProgram(p);
      const GLuint bufs[6] = {s.vbo_item, s.vbo_mesh, s.ibo_mesh, s.vbo_warp, s.ibo_warp, s.vbo_clip};
      glDeleteBuffers(6, bufs);
      const GLuint vaos[4] = {s.vao_item, s.vao_mesh, s.vao_warp, s.vao_clip};
      glDeleteVertexArrays(4, vaos);
      const GLuint fbos[2] = {s.fbo_ideal, s.fbo_out};
      glDeleteFramebuffers(2, fbos);
      const GLuint rbs[2] = {s.rb_depth, s.rb_out};
      glDeleteRenderbuffers(2, rbs);
      glDeleteTextures(1, &s.tex_ideal);
    }
  }
  if (eglGetCurrentContext() == s.ctx) eglMakeCurrent(s.dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  // The display is never terminated: EGL displays are per-process singletons, and terminating
  // it would pull the context out from under every other renderer (or the daemon) using it.
  if (s.ctx != EGL_NO_CONTEXT) eglDestroyContext(s.dpy, s.ctx);
  st.reset();
}

}  // namespace

namespace {

// Output cells of the warp grid that may show layout: the warp pass then only resamples
// those (a layout frame is mostly dark, and on a software rasteriser a full-screen bilinear
// pass costs more than the rest of the frame). Each quad is sampled every <= 8 ideal pixels,
// every cell within 7 px of a sample is kept (covers the pixels between samples and the
// bilinear footprint). Anything near or behind the projector
// plane keeps every cell: conservative, never wrong.
void used_cells(const GlState& s, const Lens& lens, const Eigen::Isometry3d& T_proj_local, std::vector<uint32_t>* out) {
  const int cu = s.cells_u, cv = s.cells_v, S = s.step;
  std::vector<char> used(static_cast<size_t>(cu) * cv, 0);
  bool all = false;
  auto mark = [&](const Eigen::Vector3d& pc) {
    if (pc.z() < kNearM) {
      all = true;
      return;
    }
    double xd, yd;
    distort(lens, pc.x() / pc.z(), pc.y() / pc.z(), &xd, &yd);
    const double u = lens.fx * xd + lens.cx, v = lens.fy * yd + lens.cy;
    if (!(std::abs(u) < kOffImagePx && std::abs(v) < kOffImagePx)) return;
    // +-7 px: half the sample spacing along a diagonal (5.7) plus the bilinear footprint.
    const int i0 = std::max(0, static_cast<int>(std::floor((u + 0.5 - kCellReachPx) / S)));
    const int i1 = std::min(cu - 1, static_cast<int>(std::floor((u + 0.5 + kCellReachPx) / S)));
    const int j0 = std::max(0, static_cast<int>(std::floor((v + 0.5 - kCellReachPx) / S)));
    const int j1 = std::min(cv - 1, static_cast<int>(std::floor((v + 0.5 + kCellReachPx) / S)));
    for (int b = j0; b <= j1; ++b)
      for (int a = i0; a <= i1; ++a) used[static_cast<size_t>(b) * cu + a] = 1;
  };
  const double px = std::max(s.rfx, s.rfy);
  for (size_t q = 0; q + 3 < s.quad_corners.size() && !all; q += 4) {
    Eigen::Vector3d c[4];
    for (int k = 0; k < 4; ++k) c[k] = T_proj_local * s.quad_corners[q + k];
    const double zmin = std::min({c[0].z(), c[1].z(), c[2].z(), c[3].z()});
    if (zmin < kNearM) {
      all = true;
      break;
    }
    // Corners 0,1 are one end, 3,2 the other (see stroke_quads); lengths in ideal pixels.
    const double len = std::max((c[3] - c[0]).norm(), (c[2] - c[1]).norm()) * px / zmin;
    const double wid = std::max((c[1] - c[0]).norm(), (c[2] - c[3]).norm()) * px / zmin;
    const int na = std::min(kMaxCellSamples, static_cast<int>(std::ceil(len / kCellSamplePx))),
              nb = std::min(kMaxCellSamples, static_cast<int>(std::ceil(wid / kCellSamplePx)));
    for (int a = 0; a <= na; ++a) {
      const double ta = na ? static_cast<double>(a) / na : 0.0;
      const Eigen::Vector3d e0 = c[0] + ta * (c[3] - c[0]), e1 = c[1] + ta * (c[2] - c[1]);
      for (int b = 0; b <= nb; ++b) mark(e0 + (nb ? static_cast<double>(b) / nb : 0.0) * (e1 - e0));
    }
  }
  out->clear();
  const int nu = cu + 1;
  for (int j = 0; j < cv; ++j)
    for (int i = 0; i < cu; ++i) {
      const size_t k = static_cast<size_t>(j) * cu + i;
      if (!s.cell_valid[k] || !(all || used[k])) continue;
      const uint32_t a = static_cast<uint32_t>(j * nu + i), b = a + 1, c = a + nu, d = c + 1;
      const uint32_t t[6] = {a, b, d, a, d, c};
      out->insert(out->end(), t, t + 6);
    }
}

}  // namespace

namespace {

// Ideal-image rectangles (x, y, w, h) holding each visible item's quads, with room for what the
// shader adds beyond the quad corners (widening to min_line_px, one pixel of anti-aliasing ramp)
// and the rasteriser's rounding. A quad near or behind the projector plane: the whole image.
void item_rects(const GlState& s, const GlRenderer& r, const Eigen::Isometry3d& T_proj_local,
                std::vector<std::array<int, 4>>* out) {
  out->clear();
  const int margin = static_cast<int>(std::ceil(0.5 * r.min_line_px)) + kRectSlackPx;
  for (const auto& rg : s.ranges) {
    auto it = r.items.find(rg.item);
    if (it == r.items.end() || !it->second.visible || rg.count == 0) continue;
    double u0 = 1e300, v0 = 1e300, u1 = -1e300, v1 = -1e300;
    const size_t q0 = static_cast<size_t>(rg.first) / 6 * 4, q1 = static_cast<size_t>(rg.first + rg.count) / 6 * 4;
    bool full = false;
    for (size_t q = q0; q < q1 && q < s.quad_corners.size(); ++q) {
      const Eigen::Vector3d pc = T_proj_local * s.quad_corners[q];
      double u, v;
      if (!to_pixel(s, r.lens(), pc, &u, &v)) {
        full = true;
        break;
      }
      u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
    }
    if (full) {
      out->assign(1, {0, 0, s.rw, s.rh});
      return;
    }
    // Pixel centres at integers (OpenCV), so pixel k spans [k - 0.5, k + 0.5).
    const int x0 = std::max(0, static_cast<int>(std::floor(std::max(u0, -kOffImagePx))) - margin);
    const int y0 = std::max(0, static_cast<int>(std::floor(std::max(v0, -kOffImagePx))) - margin);
    const int x1 = std::min(s.rw, static_cast<int>(std::ceil(std::min(u1, kOffImagePx))) + margin + 1);
    const int y1 = std::min(s.rh, static_cast<int>(std::ceil(std::min(v1, kOffImagePx))) + margin + 1);
    if (x1 > x0 && y1 > y0) out->push_back({x0, y0, x1 - x0, y1 - y0});
  }
}

}  // namespace

namespace {

// Per item rectangle (s.rects, output pixels): the occluder clipped to the frustum of the
// rectangle's undistorted bounds (plus the near plane) and cut into sub-triangles whose
// projected edges are <= kMeshPiecePx ideal pixels, in the projector frame.
void occluder_pieces(GlState& s, const Lens& l, const Eigen::Isometry3d& T_proj_local) {
  s.clip_soup.clear();
  s.clip_ranges.assign(s.rects.size(), {0, 0});
  std::vector<Eigen::Vector3d> cam(s.mesh_local.size());
  for (size_t i = 0; i < cam.size(); ++i) cam[i] = T_proj_local * s.mesh_local[i];
  const double fpx = std::max(l.fx, l.fy);
  for (size_t r = 0; r < s.rects.size(); ++r) {
    const auto& rc = s.rects[r];
    // Undistorted bounds of the rectangle's border (kRectMarginPx beyond its pixels' edges); a
    // border point without a ray: the whole field (the frustum planes are then only the near plane).
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    bool all = false;
    const double u0 = rc[0] - 0.5 - kRectMarginPx, u1 = rc[0] + rc[2] - 0.5 + kRectMarginPx,
                 v0 = rc[1] - 0.5 - kRectMarginPx, v1 = rc[1] + rc[3] - 0.5 + kRectMarginPx;
    const int N = kRectBorderSamples;
    for (int i = 0; i <= N && !all; ++i)
      for (int e = 0; e < 4; ++e) {
        const double f = static_cast<double>(i) / N;
        const double u = e < 2 ? u0 + f * (u1 - u0) : (e == 2 ? u0 : u1),
                     v = e < 2 ? (e == 0 ? v0 : v1) : v0 + f * (v1 - v0);
        double x, y;
        if (!undistort(l, (u - l.cx) / l.fx, (v - l.cy) / l.fy, &x, &y)) {
          all = true;
          break;
        }
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
    // Half-spaces a.p >= 0 (through the projector centre) and z >= near.
    std::vector<Eigen::Vector4d> planes = {Eigen::Vector4d(0, 0, 1, -kNearM)};
    if (!all) {
      planes.emplace_back(1, 0, -x0, 0);
      planes.emplace_back(-1, 0, x1, 0);
      planes.emplace_back(0, 1, -y0, 0);
      planes.emplace_back(0, -1, y1, 0);
    }
    const GLint first = static_cast<GLint>(s.clip_soup.size() / 3);
    std::vector<Eigen::Vector3d> poly, next;
    for (size_t t = 0; t + 2 < s.mesh_t_ref->size(); t += 3) {
      const uint32_t* tri = s.mesh_t_ref->data() + t;
      if (tri[0] >= cam.size() || tri[1] >= cam.size() || tri[2] >= cam.size()) continue;
      poly = {cam[tri[0]], cam[tri[1]], cam[tri[2]]};
      for (const auto& pl : planes) {
        next.clear();
        for (size_t i = 0; i < poly.size(); ++i) {
          const Eigen::Vector3d &a = poly[i], &b = poly[(i + 1) % poly.size()];
          const double da = pl.head<3>().dot(a) + pl[3], db = pl.head<3>().dot(b) + pl[3];
          if (da >= 0) next.push_back(a);
          if ((da >= 0) != (db >= 0)) next.push_back(a + (b - a) * (da / (da - db)));
        }
        poly.swap(next);
        if (poly.size() < 3) break;
      }
      if (poly.size() < 3) continue;
      // The return type is spelled out: deduced, it is an Eigen expression holding a reference to
      // the temporary vector, read after the lambda returned (ASan: stack-use-after-scope).
      auto px = [&](const Eigen::Vector3d& p) -> Eigen::Vector2d {
        return Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()) * fpx;
      };
      for (size_t i = 1; i + 1 < poly.size(); ++i) {
        const Eigen::Vector3d &A = poly[0], &B = poly[i], &C = poly[i + 1];
        const double e = std::max({(px(B) - px(A)).norm(), (px(C) - px(A)).norm(), (px(C) - px(B)).norm()});
        const int m = std::max(1, std::min(kMaxTriangleSplits, static_cast<int>(std::ceil(e / kMeshPiecePx))));
        auto G = [&](int a, int b) {
          return Eigen::Vector3d(A + (B - A) * (static_cast<double>(a) / m) + (C - A) * (static_cast<double>(b) / m));
        };
        auto emit = [&](const Eigen::Vector3d& q) {
          s.clip_soup.push_back(static_cast<float>(q.x()));
          s.clip_soup.push_back(static_cast<float>(q.y()));
          s.clip_soup.push_back(static_cast<float>(q.z()));
        };
        for (int a = 0; a < m; ++a)
          for (int b = 0; a + b < m; ++b) {
            emit(G(a, b)), emit(G(a + 1, b)), emit(G(a, b + 1));
            if (a + b < m - 1) emit(G(a + 1, b)), emit(G(a + 1, b + 1)), emit(G(a, b + 1));
          }
      }
    }
    s.clip_ranges[r] = {first, static_cast<GLint>(s.clip_soup.size() / 3) - first};
  }
}

}  // namespace

GlRenderer::GlRenderer() = default;

GlRenderer::~GlRenderer() { release(gl_); }

bool GlRenderer::is_open() const { return gl_ != nullptr; }
int GlRenderer::render_width() const { return gl_ ? gl_->rw : 0; }
int GlRenderer::render_height() const { return gl_ ? gl_->rh : 0; }
size_t GlRenderer::num_quads() const {
  size_t n = 0;
  for (const auto& kv : items) n += kv.second.strokes.size();
  return n;
}

namespace {

// The EGL display: the caller's (checked to be initialised) or an own surfaceless Mesa one.
Error open_display(void* display, GlState& s) {
  if (display) {
    s.dpy = static_cast<EGLDisplay>(display);
    if (!eglQueryString(s.dpy, EGL_VERSION))
      return make_error(BIMPROJ_E_INVALID_ARGUMENT, "the EGL display passed in is not a valid, initialised display");
    return Error::ok();
  }
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!has_ext(client, "EGL_MESA_platform_surfaceless") || !has_ext(client, "EGL_EXT_platform_base"))
    return make_error(BIMPROJ_E_UNSUPPORTED,
                      "EGL has no surfaceless platform (EGL_MESA_platform_surfaceless; install libegl-mesa0)");
  auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (!get_display) return make_error(BIMPROJ_E_UNSUPPORTED, "eglGetPlatformDisplayEXT not found");
  s.dpy = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (s.dpy == EGL_NO_DISPLAY) return egl_fail("eglGetPlatformDisplayEXT(surfaceless)");
  EGLint major = 0, minor = 0;
  if (!eglInitialize(s.dpy, &major, &minor)) return egl_fail("eglInitialize(surfaceless)");
  return Error::ok();
}

// A surfaceless GLES 3.0 context on s.dpy; the caller's bound EGL API is restored.
Error create_context(GlState& s) {
  const char* exts = eglQueryString(s.dpy, EGL_EXTENSIONS);
  if (!has_ext(exts, "EGL_KHR_surfaceless_context"))
    return make_error(BIMPROJ_E_UNSUPPORTED, "EGL display lacks EGL_KHR_surfaceless_context");
  const EGLenum prev_api = eglQueryAPI();
  if (!eglBindAPI(EGL_OPENGL_ES_API)) return egl_fail("eglBindAPI(GLES)");
  EGLConfig cfg = nullptr;
  if (!has_ext(exts, "EGL_KHR_no_config_context")) {
    const EGLint want[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_SURFACE_TYPE, 0, EGL_NONE};
    EGLint n = 0;
    if (!eglChooseConfig(s.dpy, want, &cfg, 1, &n) || n < 1) {
      if (prev_api != EGL_NONE) eglBindAPI(prev_api);
      return egl_fail("eglChooseConfig(GLES 3)");
    }
  }
  const EGLint ctx_attr[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0, EGL_NONE};
  s.ctx = eglCreateContext(s.dpy, cfg, EGL_NO_CONTEXT, ctx_attr);
  if (prev_api != EGL_OPENGL_ES_API && prev_api != EGL_NONE) eglBindAPI(prev_api);
  if (s.ctx == EGL_NO_CONTEXT) return egl_fail("eglCreateContext(GLES 3.0)");
  return Error::ok();
}

// The item, depth and remap programs (vertex distortion chosen here) and their uniforms.
Error setup_programs(GlState& s, const Lens& lens) {
  s.distorted = lens.distorted();
  s.vertex_distort = false;
  if (s.distorted) {
    const char* mode = std::getenv("BIMPROJ_RENDER_DISTORT");
    const bool want_remap = mode && std::strcmp(mode, "remap") == 0;
    if (!want_remap) s.vertex_distort = vertex_distort_radius(lens, &s.r2max);
  }
  const std::string prefix =
      std::string("#version 300 es\n") + (s.vertex_distort ? "#define DISTORT 1\n" : "") + kClipGlsl;
  if (auto e = program(kItemVs, kItemFs, &s.prog_item, prefix.c_str())) return e;
  if (auto e = program(kDepthVs, kDepthFs, &s.prog_depth, prefix.c_str())) return e;
  const char* names[7] = {"u_mv", "u_K", "u_d", "u_k3", "u_r2max", "u_size", "u_depth"};
  for (int i = 0; i < 7; ++i) {
    s.u_item_clip[i] = glGetUniformLocation(s.prog_item, names[i]);
    s.u_depth_clip[i] = glGetUniformLocation(s.prog_depth, names[i]);
  }
  if (auto e = program(kRemapVs, kRemapFs, &s.prog_remap)) return e;
  s.u_item_mvp = glGetUniformLocation(s.prog_item, "u_mvp");
  s.u_item_eye = glGetUniformLocation(s.prog_item, "u_eye");
  s.u_item_lift = glGetUniformLocation(s.prog_item, "u_lift");
  s.u_item_half_vp = glGetUniformLocation(s.prog_item, "u_half_viewport");
  s.u_item_min_px = glGetUniformLocation(s.prog_item, "u_min_half_px");
  s.u_item_value = glGetUniformLocation(s.prog_item, "u_value");
  s.u_item_background = glGetUniformLocation(s.prog_item, "u_background");
  s.u_depth_mvp = glGetUniformLocation(s.prog_depth, "u_mvp");
  s.u_remap_img = glGetUniformLocation(s.prog_remap, "u_img");
  return Error::ok();
}

// The ideal image's size and intrinsics: the remap's when it warps, else the lens's own.
Error ideal_image(GlState& s, const Lens& lens, int max_size, Remap* rm) {
  if (s.distorted && !s.vertex_distort) {
    if (auto e = compute_remap(lens, std::min(max_size, kMaxImageSidePx), rm)) return e;
  } else {
    rm->width = lens.width;
    rm->height = lens.height;
    rm->fx = lens.fx;
    rm->fy = lens.fy;
    rm->cx = lens.cx;
    rm->cy = lens.cy;
  }
  s.rw = rm->width;
  s.rh = rm->height;
  s.rfx = rm->fx;
  s.rfy = rm->fy;
  s.rcx = rm->cx;
  s.rcy = rm->cy;
  return Error::ok();
}

// The ideal image's framebuffer: R8 texture (the warp pass samples it) + depth24.
Error setup_ideal_target(GlState& s) {
  glGenTextures(1, &s.tex_ideal);
  glBindTexture(GL_TEXTURE_2D, s.tex_ideal);
  glTexStorage2D(GL_TEXTURE_2D, 1, GL_R8, s.rw, s.rh);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glGenRenderbuffers(1, &s.rb_depth);
  glBindRenderbuffer(GL_RENDERBUFFER, s.rb_depth);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, s.rw, s.rh);
  glGenFramebuffers(1, &s.fbo_ideal);
  glBindFramebuffer(GL_FRAMEBUFFER, s.fbo_ideal);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, s.tex_ideal, 0);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, s.rb_depth);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    return make_error(BIMPROJ_E_UNSUPPORTED, "ideal-image framebuffer (R8 + depth24) incomplete");
  return Error::ok();
}

// The remap pass (distorted lens without vertex distortion): the warp mesh and the output
// framebuffer at the lens's size.
Error setup_warp(GlState& s, const Lens& lens, const Remap& rm) {
  glGenVertexArrays(1, &s.vao_warp);
  glGenBuffers(1, &s.vbo_warp);
  glGenBuffers(1, &s.ibo_warp);
  glBindVertexArray(s.vao_warp);
  glBindBuffer(GL_ARRAY_BUFFER, s.vbo_warp);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(rm.nodes.size() * sizeof(float)), rm.nodes.data(),
               GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 4 * sizeof(float), reinterpret_cast<void*>(0));
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, 4 * sizeof(float), reinterpret_cast<void*>(2 * sizeof(float)));
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, s.ibo_warp);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(rm.triangles.size() * sizeof(uint32_t)),
               rm.triangles.data(), GL_STATIC_DRAW);
  s.warp_indices = static_cast<GLsizei>(rm.triangles.size());
  s.cells_u = rm.cells_u;
  s.cells_v = rm.cells_v;
  s.step = rm.step;
  s.cell_valid = rm.cell_valid;
  glBindVertexArray(0);
  glGenRenderbuffers(1, &s.rb_out);
  glBindRenderbuffer(GL_RENDERBUFFER, s.rb_out);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_R8, lens.width, lens.height);
  glGenFramebuffers(1, &s.fbo_out);
  glBindFramebuffer(GL_FRAMEBUFFER, s.fbo_out);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, s.rb_out);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    return make_error(BIMPROJ_E_UNSUPPORTED, "output framebuffer (R8) incomplete");
  return Error::ok();
}

// Everything GL needs once the context is current: version and size checks, programs, render
// targets and the vertex arrays that upload() and render() fill.
Error setup_gl(GlState& s, const Lens& lens, std::string* renderer_name) {
  const char* ver = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  if (!ver || std::strncmp(ver, "OpenGL ES 3", 11) != 0)
    return make_error(BIMPROJ_E_UNSUPPORTED, std::string("need OpenGL ES 3, got ") + (ver ? ver : "nothing"));
  const char* rn = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  *renderer_name = rn ? rn : "";
  GLint max_tex = 0, max_rb = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_tex);
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
  const int max_size = std::min(max_tex, max_rb);
  if (lens.width > max_size || lens.height > max_size)
    return make_error(BIMPROJ_E_UNSUPPORTED, "image larger than the GL limit " + std::to_string(max_size));
  if (auto e = setup_programs(s, lens)) return e;
  Remap rm;
  if (auto e = ideal_image(s, lens, max_size, &rm)) return e;
  if (auto e = setup_ideal_target(s)) return e;
  if (s.distorted && !s.vertex_distort)
    if (auto e = setup_warp(s, lens, rm)) return e;
  glGenVertexArrays(1, &s.vao_item);
  glGenVertexArrays(1, &s.vao_mesh);
  glGenBuffers(1, &s.vbo_item);
  glGenBuffers(1, &s.vbo_mesh);
  glGenBuffers(1, &s.ibo_mesh);
  if (s.vertex_distort) {
    glGenVertexArrays(1, &s.vao_clip);
    glGenBuffers(1, &s.vbo_clip);
    glBindVertexArray(s.vao_clip);
    glBindBuffer(GL_ARRAY_BUFFER, s.vbo_clip);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), reinterpret_cast<void*>(0));
    glBindVertexArray(0);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  return gl_check("renderer setup");
}

}  // namespace

Error GlRenderer::open(void* display, const Lens& lens) {
  auto st = std::make_unique<GlState>();
  GlState& s = *st;
  if (auto e = open_display(display, s)) return e;
  if (auto e = create_context(s)) return e;
  lens_ = lens;
  // From here gl_ owns the context; a failure below releases it.
  gl_ = std::move(st);
  Error err;
  {
    Current cur(s);
    err = cur.ok() ? setup_gl(s, lens, &gl_renderer_) : egl_fail("eglMakeCurrent(surfaceless)");
  }
  if (err) {
    release(gl_);
    return err;
  }
  geometry_dirty_ = true;
  return Error::ok();
}

void GlRenderer::set_occluder(std::vector<double> vertices, std::vector<uint32_t> triangles) {
  mesh_v_ = std::move(vertices);
  mesh_t_ = std::move(triangles);
  geometry_dirty_ = true;
}

Error GlRenderer::upload() {
  GlState& s = *gl_;
  // Local origin: the middle of everything, so float32 vertices keep sub-millimetre precision
  // on georeferenced sites millions of metres from the bim origin.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (size_t i = 0; i + 2 < mesh_v_.size(); i += 3) {
    const Eigen::Vector3d p(mesh_v_[i], mesh_v_[i + 1], mesh_v_[i + 2]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  for (const auto& kv : items)
    for (const Stroke& st : kv.second.strokes) {
      lo = lo.cwiseMin(st.a).cwiseMin(st.b);
      hi = hi.cwiseMax(st.a).cwiseMax(st.b);
    }
  s.origin = lo.x() <= hi.x() ? Eigen::Vector3d(0.5 * (lo + hi)) : Eigen::Vector3d::Zero();

  std::vector<GpuVertex> verts;
  s.ranges.clear();
  s.quads = 0;
  for (const auto& kv : items) {
    const GLint first = static_cast<GLint>(verts.size());
    for (const Stroke& st : kv.second.strokes)
      stroke_quads(st, line_width, s.origin, &verts, s.vertex_distort ? kStrokePiece : 0.0);
    s.quads += kv.second.strokes.size();
    s.ranges.push_back({kv.first, first, static_cast<GLsizei>(verts.size() - first)});
  }
  // Quad corners for the warp pass's cell culling (triangles 0,1,2 / 0,2,3 of each quad).
  s.quad_corners.clear();
  for (size_t q = 0; q + 5 < verts.size(); q += 6)
    for (int k : {0, 1, 2, 5})
      s.quad_corners.emplace_back(verts[q + k].p[0] + verts[q + k].side[0], verts[q + k].p[1] + verts[q + k].side[1],
                                  verts[q + k].p[2] + verts[q + k].side[2]);
  glBindVertexArray(s.vao_item);
  glBindBuffer(GL_ARRAY_BUFFER, s.vbo_item);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(verts.size() * sizeof(GpuVertex)), verts.data(),
               GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(GpuVertex), reinterpret_cast<void*>(0));
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(GpuVertex), reinterpret_cast<void*>(3 * sizeof(float)));
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 3, GL_FLOAT, GL_FALSE, sizeof(GpuVertex), reinterpret_cast<void*>(6 * sizeof(float)));
  glEnableVertexAttribArray(3);
  glVertexAttribPointer(3, 3, GL_FLOAT, GL_FALSE, sizeof(GpuVertex), reinterpret_cast<void*>(9 * sizeof(float)));
  glEnableVertexAttribArray(4);
  glVertexAttribPointer(4, 3, GL_FLOAT, GL_FALSE, sizeof(GpuVertex), reinterpret_cast<void*>(12 * sizeof(float)));
  glEnableVertexAttribArray(5);
  glVertexAttribPointer(5, 1, GL_FLOAT, GL_FALSE, sizeof(GpuVertex), reinterpret_cast<void*>(15 * sizeof(float)));

  std::vector<float> mv(mesh_v_.size());
  for (size_t i = 0; i < mesh_v_.size(); ++i) mv[i] = static_cast<float>(mesh_v_[i] - s.origin[i % 3]);
  s.mesh_local.clear();
  s.mesh_t_ref = &mesh_t_;
  for (size_t i = 0; i + 2 < mesh_v_.size(); i += 3)
    s.mesh_local.emplace_back(mesh_v_[i] - s.origin.x(), mesh_v_[i + 1] - s.origin.y(), mesh_v_[i + 2] - s.origin.z());
  glBindVertexArray(s.vao_mesh);
  glBindBuffer(GL_ARRAY_BUFFER, s.vbo_mesh);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(mv.size() * sizeof(float)), mv.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), reinterpret_cast<void*>(0));
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, s.ibo_mesh);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh_t_.size() * sizeof(uint32_t)), mesh_t_.data(),
               GL_STATIC_DRAW);
  s.mesh_indices = static_cast<GLsizei>(mesh_t_.size());
  glBindVertexArray(0);
  geometry_dirty_ = false;
  return gl_check("uploading geometry");
}

namespace {

// Occluder: depth only, pushed slightly back so marks lying on the very surface win.
void draw_occluder(GlState& s, const GlRenderer& r, const Lens& lens, const Eigen::Matrix4f& mvp,
                   const Eigen::Matrix4f& mv, const Eigen::Isometry3d& T_proj_local) {
  glUseProgram(s.prog_depth);
  glUniformMatrix4fv(s.u_depth_mvp, 1, GL_FALSE, mvp.data());
  set_clip_uniforms(s, s.u_depth_clip, lens, mv);
  glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
  glDepthFunc(GL_LESS);
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(kOccluderOffsetFactor, kOccluderOffsetUnits);
  glBindVertexArray(s.vao_mesh);
  // Depth matters only where marks are: the occluder is drawn once per visible item, scissored
  // to the item's screen rectangle (a full-frame depth pass was the largest cost of a frame).
  item_rects(s, r, T_proj_local, &s.rects);
  if (!s.rects.empty()) glEnable(GL_SCISSOR_TEST);
  if (s.vertex_distort) {
    // The occluder's depth matters only inside the item rectangles: each mesh triangle is
    // clipped to each rectangle's frustum (its undistorted bounds) on the CPU and cut into
    // sub-triangles of <= kMeshPiecePx ideal pixels, so that per-vertex distortion bends it
    // like the marks; drawn in the projector frame (u_mv = identity).
    occluder_pieces(s, lens, T_proj_local);
    const Eigen::Matrix4f id = Eigen::Matrix4f::Identity();
    set_clip_uniforms(s, s.u_depth_clip, lens, id);
    glBindVertexArray(s.vao_clip);
    glBindBuffer(GL_ARRAY_BUFFER, s.vbo_clip);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(s.clip_soup.size() * sizeof(float)), s.clip_soup.data(),
                 GL_STREAM_DRAW);
    for (size_t i = 0; i < s.rects.size(); ++i) {
      const auto& rc = s.rects[i];
      if (s.clip_ranges[i][1] == 0) continue;
      glScissor(rc[0], rc[1], rc[2], rc[3]);
      glDrawArrays(GL_TRIANGLES, s.clip_ranges[i][0], s.clip_ranges[i][1]);
    }
  } else {
    for (const auto& rc : s.rects) {
      glScissor(rc[0], rc[1], rc[2], rc[3]);
      glDrawElements(GL_TRIANGLES, s.mesh_indices, GL_UNSIGNED_INT, nullptr);
    }
  }
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_POLYGON_OFFSET_FILL);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
}

// The marks of the visible items, blended so the strongest coverage wins.
void draw_items(GlState& s, const GlRenderer& r, const Lens& lens, const Eigen::Matrix4f& mvp,
                const Eigen::Matrix4f& mv, const Eigen::Vector3f& eye) {
  glUseProgram(s.prog_item);
  glUniformMatrix4fv(s.u_item_mvp, 1, GL_FALSE, mvp.data());
  set_clip_uniforms(s, s.u_item_clip, lens, mv);
  glUniform3f(s.u_item_eye, eye.x(), eye.y(), eye.z());
  glUniform1f(s.u_item_lift, static_cast<float>(r.lift));
  glUniform2f(s.u_item_half_vp, 0.5f * s.rw, 0.5f * s.rh);
  glUniform1f(s.u_item_min_px, static_cast<float>(0.5 * r.min_line_px));
  glUniform1f(s.u_item_value, r.foreground / 255.0f);
  glUniform1f(s.u_item_background, r.background / 255.0f);
  glDepthMask(GL_FALSE);  // marks do not hide each other
  glEnable(GL_BLEND);
  glBlendEquation(r.foreground >= r.background ? GL_MAX : GL_MIN);  // the strongest coverage wins
  glDepthFunc(GL_LEQUAL);
  glBindVertexArray(s.vao_item);
  // Consecutive visible items are one draw call.
  GLint first = 0;
  GLsizei count = 0;
  for (const auto& rg : s.ranges) {
    auto it = r.items.find(rg.item);
    const bool vis = it != r.items.end() && it->second.visible;
    if (vis && count > 0 && first + count == rg.first) {
      count += rg.count;
      continue;
    }
    if (count > 0) glDrawArrays(GL_TRIANGLES, first, count);
    first = rg.first;
    count = vis ? rg.count : 0;
  }
  if (count > 0) glDrawArrays(GL_TRIANGLES, first, count);
  glDisable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glDepthMask(GL_TRUE);
  glDisable(GL_DEPTH_TEST);
  glBindVertexArray(0);
}

// The remap pass: the ideal image warped through the lens into the output framebuffer.
void warp_pass(GlState& s, const Lens& lens, uint8_t background, const Eigen::Isometry3d& T_proj_local) {
  glBindFramebuffer(GL_FRAMEBUFFER, s.fbo_out);
  glViewport(0, 0, lens.width, lens.height);
  // Cells without a valid ray are not drawn: they keep the background.
  glClearColor(background / 255.0f, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  glUseProgram(s.prog_remap);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, s.tex_ideal);
  glUniform1i(s.u_remap_img, 0);
  // Start pass 1 now (llvmpipe defers work to the flush): its rasteriser threads run while
  // this thread finds the cells to warp.
  glFlush();
  used_cells(s, lens, T_proj_local, &s.cell_indices);
  glBindVertexArray(s.vao_warp);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(s.cell_indices.size() * sizeof(uint32_t)),
               s.cell_indices.data(), GL_STREAM_DRAW);
  if (!s.cell_indices.empty())
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(s.cell_indices.size()), GL_UNSIGNED_INT, nullptr);
  glBindVertexArray(0);
  glActiveTexture(GL_TEXTURE0);
}

}  // namespace

Error GlRenderer::render(const Eigen::Isometry3d& T_bim_projector) {
  if (!gl_) return make_error(BIMPROJ_E_STATE, "renderer not open");
  GlState& s = *gl_;
  Current cur(s);
  if (!cur.ok()) return egl_fail("eglMakeCurrent");
  if (geometry_dirty_)
    if (auto e = upload()) return e;
  // In double up to the last step: pose and origin may both be ~1e6 m while their difference is metres.
  Eigen::Isometry3d T_proj_local = T_bim_projector.inverse() * Eigen::Translation3d(s.origin);
  const Eigen::Matrix4f mvp =
      (projection(s.rfx, s.rfy, s.rcx, s.rcy, s.rw, s.rh) * T_proj_local.matrix()).cast<float>();
  const Eigen::Vector3f eye = (T_bim_projector.translation() - s.origin).cast<float>();
  const Eigen::Matrix4f mv = T_proj_local.matrix().cast<float>();

  glBindFramebuffer(GL_FRAMEBUFFER, s.fbo_ideal);
  glViewport(0, 0, s.rw, s.rh);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  glDisable(GL_DITHER);  // exact gray levels for the tests and the camera check
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glDepthMask(GL_TRUE);
  // Outside the lens's valid area the remap shows the background, so clear with it.
  glClearColor(background / 255.0f, 0, 0, 1);
  glClearDepthf(1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  if (s.mesh_indices > 0) draw_occluder(s, *this, lens_, mvp, mv, T_proj_local);
  draw_items(s, *this, lens_, mvp, mv, eye);
  if (s.distorted && !s.vertex_distort) warp_pass(s, lens_, background, T_proj_local);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (auto e = gl_check("render")) return e;
  has_frame_ = true;
  return Error::ok();
}

Error GlRenderer::read_gray8(uint8_t* out) {
  if (!gl_) return make_error(BIMPROJ_E_STATE, "renderer not open");
  if (!has_frame_) return make_error(BIMPROJ_E_STATE, "nothing rendered yet");
  GlState& s = *gl_;
  Current cur(s);
  if (!cur.ok()) return egl_fail("eglMakeCurrent");
  const int W = lens_.width, H = lens_.height;
  glBindFramebuffer(GL_READ_FRAMEBUFFER, s.distorted && !s.vertex_distort ? s.fbo_out : s.fbo_ideal);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  GLint fmt = 0, type = 0;
  glGetIntegerv(GL_IMPLEMENTATION_COLOR_READ_FORMAT, &fmt);
  glGetIntegerv(GL_IMPLEMENTATION_COLOR_READ_TYPE, &type);
  if (fmt == GL_RED && type == GL_UNSIGNED_BYTE) {
    glReadPixels(0, 0, W, H, GL_RED, GL_UNSIGNED_BYTE, out);  // one byte per pixel, straight into the caller's buffer
  } else {
    // RGBA8 is the one read format GLES guarantees.
    s.scratch.resize(static_cast<size_t>(W) * H * 4);
    glReadPixels(0, 0, W, H, GL_RGBA, GL_UNSIGNED_BYTE, s.scratch.data());
    for (size_t i = 0, n = static_cast<size_t>(W) * H; i < n; ++i) out[i] = s.scratch[4 * i];
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  return gl_check("glReadPixels");
}

}  // namespace bimproj::render
