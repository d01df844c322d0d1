// SPDX-License-Identifier: Apache-2.0
// display.backend = kms: the projector as a DRM/KMS output, full screen, drawn through GBM +
// EGL and page-flipped on vblank (the legacy KMS path kmscube takes).
//
// The layout renderer keeps its own surfaceless context; this back end uploads the gray8
// frame it read back into a texture and draws one full-screen quad. Why not render straight
// into the GBM surface: the frame the daemon publishes on PROJECTOR_FRAME and hands to the
// closed-loop check is then exactly what is lit; the black path needs nothing of the renderer
// (a renderer that fails or stalls cannot hold light on the wall); and the C API needs no
// context sharing. The price is one width*height upload per frame (`make bench`, "kms").
//
// Dark on every path: show() of an unlit frame is glClear black; a frame shown while a flip
// is pending replaces the one queued behind it, so black is on the screen at most two vblanks
// after the gate closed (start() refuses a mode slower than twice display.frame_rate_hz, so
// that is within one frame period). If the process dies the kernel removes its framebuffers
// and turns the CRTC off.
#include <fcntl.h>
#include <gbm.h>
#include <poll.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>
#include <xf86drm.h>
#include <xf86drmMode.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES2/gl2.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "backends.hpp"
#include "config.hpp"

namespace bimprojd {
namespace {

std::string connector_name(const drmModeConnector* c) {
  const char* t = drmModeGetConnectorTypeName(c->connector_type);
  return std::string(t ? t : "Unknown") + "-" + std::to_string(c->connector_type_id);
}

double refresh_hz(const drmModeModeInfo& m) {
  if (m.htotal && m.vtotal) return m.clock * 1000.0 / (double(m.htotal) * m.vtotal);
  return m.vrefresh;
}

std::string mode_name(const drmModeModeInfo& m) {
  char b[64];
  std::snprintf(b, sizeof b, "%ux%u@%.0f", m.hdisplay, m.vdisplay, refresh_hz(m));
  return b;
}

bool has_extension(const char* list, const char* name) {
  if (!list) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)); p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

GLuint compile(GLenum type, const char* src) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    glDeleteShader(s);
    return 0;
  }
  return s;
}

class KmsDisplay final : public Display {
 public:
  ~KmsDisplay() override { close_all(); }
  const char* name() const override { return "kms"; }
  int fd() const override { return fd_; }

  bool open(const Config& c, std::string* error) {
    w_ = int(c.display_width);
    h_ = int(c.display_height);
    const std::string& dev = c.display_device;
    struct stat st {};
    if (::stat(dev.c_str(), &st) != 0) {
      *error = "kms: no DRM device node " + dev + " (" + std::strerror(errno) +
               "): no display driver loaded, or display.device names the wrong card";
      return false;
    }
    if (!S_ISCHR(st.st_mode) || major(st.st_rdev) != 226) {  // 226: the DRM character major
      *error = "kms: " + dev + " is not a DRM device node (want /dev/dri/cardN)";
      return false;
    }
    fd_ = ::open(dev.c_str(), O_RDWR | O_CLOEXEC);
    if (fd_ < 0) {
      *error = "kms: cannot open " + dev + ": " + std::strerror(errno);
      return false;
    }
    if (!drmIsKMS(fd_)) {
      *error = "kms: " + dev + " is not a KMS device (a render-only node or a GPU without display outputs)";
      return false;
    }
    drmModeRes* res = drmModeGetResources(fd_);
    if (!res) {
      *error = "kms: " + dev + ": cannot read the KMS resources: " + std::strerror(errno);
      return false;
    }
    const bool ok = pick_output(c, res, error);
    drmModeFreeResources(res);
    if (!ok) return false;
    // The layout is shown at most twice a vblank behind the gate; slower scanout breaks the
    // "black within one frame period" promise of DESIGN.md §5.
    if (refresh_hz(mode_) < 2 * c.display_frame_rate_hz) {
      *error = "kms: mode " + mode_name(mode_) + " refreshes slower than twice display.frame_rate_hz (" +
               std::to_string(c.display_frame_rate_hz) + " Hz): black could lag a frame period";
      return false;
    }
    return open_egl(dev, error) && present_black_now(error);
  }

  bool show(const Frame& f, std::string* error) override {
    next_lit_ = f.lit && f.gray.size() == static_cast<size_t>(w_) * h_;
    if (next_lit_) next_ = f.gray;
    have_next_ = true;
    if (flip_pending_) return true;  // presented from on_readable() when the flip completes
    return present(error);
  }

  bool on_readable(std::string* error) override {
    drmEventContext ev{};
    ev.version = 2;
    ev.page_flip_handler = &KmsDisplay::flip_done;
    if (drmHandleEvent(fd_, &ev) != 0) {
      *error = std::string("kms: reading DRM events failed: ") + std::strerror(errno);
      return false;
    }
    if (!flip_pending_ && have_next_) return present(error);
    return true;
  }

 private:
  static void flip_done(int, unsigned, unsigned, unsigned, void* data) {
    auto* self = static_cast<KmsDisplay*>(data);
    self->flip_pending_ = false;
    // The buffer that was on screen until this flip can be drawn into again.
    if (self->shown_bo_) gbm_surface_release_buffer(self->gsurf_, self->shown_bo_);
    self->shown_bo_ = self->queued_bo_;
    self->queued_bo_ = nullptr;
  }

  bool pick_output(const Config& c, drmModeRes* res, std::string* error) {
    std::string names;
    drmModeConnector* conn = nullptr;
    for (int i = 0; i < res->count_connectors && !conn; ++i) {
      drmModeConnector* k = drmModeGetConnector(fd_, res->connectors[i]);
      if (!k) continue;
      const std::string n = connector_name(k);
      names += (names.empty() ? "" : ", ") + n + (k->connection == DRM_MODE_CONNECTED ? " (connected)" : "");
      const bool want = c.display_connector == "auto" ? k->connection == DRM_MODE_CONNECTED : n == c.display_connector;
      if (want) conn = k;
      else drmModeFreeConnector(k);
    }
    if (!conn) {
      *error = c.display_connector == "auto"
                   ? "kms: no connected connector on " + c.display_device +
                         " (connectors: " + (names.empty() ? "none" : names) + ")"
                   : "kms: connector " + c.display_connector + " not found on " + c.display_device +
                         " (connectors: " + (names.empty() ? "none" : names) + ")";
      return false;
    }
    connector_ = conn->connector_id;
    const std::string cname = connector_name(conn);
    if (conn->connection != DRM_MODE_CONNECTED) {
      *error = "kms: connector " + cname + " is not connected (is the projector plugged in and on?)";
      drmModeFreeConnector(conn);
      return false;
    }
    unsigned want_hz = 0;
    if (c.display_mode != "auto") std::sscanf(c.display_mode.c_str(), "%*ux%*u@%u", &want_hz);
    int best = -1;
    std::string offered;
    for (int i = 0; i < conn->count_modes; ++i) {
      const drmModeModeInfo& m = conn->modes[i];
      offered += (offered.empty() ? "" : ", ") + mode_name(m);
      if (m.hdisplay != w_ || m.vdisplay != h_) continue;
      if (want_hz && std::fabs(refresh_hz(m) - want_hz) > 0.5) continue;
      // The connector's preferred mode first, else the fastest refresh: the shortest blank latency.
      if (best < 0 || (m.type & DRM_MODE_TYPE_PREFERRED) ||
          (!(conn->modes[best].type & DRM_MODE_TYPE_PREFERRED) && refresh_hz(m) > refresh_hz(conn->modes[best])))
        best = i;
    }
    if (best < 0) {
      *error = "kms: connector " + cname + " offers no mode " + std::to_string(w_) + "x" + std::to_string(h_) +
               (want_hz ? "@" + std::to_string(want_hz) : "") +
               " (display.width/height/mode; offered: " + (offered.empty() ? "none" : offered) + ")";
      drmModeFreeConnector(conn);
      return false;
    }
    mode_ = conn->modes[best];
    // A CRTC this connector can drive: its current encoder's, else the first possible one.
    crtc_ = 0;
    if (drmModeEncoder* e = conn->encoder_id ? drmModeGetEncoder(fd_, conn->encoder_id) : nullptr) {
      crtc_ = e->crtc_id;
      drmModeFreeEncoder(e);
    }
    for (int i = 0; i < conn->count_encoders && !crtc_; ++i) {
      drmModeEncoder* e = drmModeGetEncoder(fd_, conn->encoders[i]);
      if (!e) continue;
      for (int j = 0; j < res->count_crtcs && !crtc_; ++j)
        if (e->possible_crtcs & (1u << j)) crtc_ = res->crtcs[j];
      drmModeFreeEncoder(e);
    }
    drmModeFreeConnector(conn);
    if (!crtc_) {
      *error = "kms: no CRTC can drive connector " + cname;
      return false;
    }
    cname_ = cname;
    return true;
  }

  bool open_egl(const std::string& dev, std::string* error) {
    gbm_ = gbm_create_device(fd_);
    if (!gbm_) {
      *error = "kms: " + dev + ": GBM has no driver for this device";
      return false;
    }
    gsurf_ = gbm_surface_create(gbm_, w_, h_, GBM_FORMAT_XRGB8888, GBM_BO_USE_SCANOUT | GBM_BO_USE_RENDERING);
    if (!gsurf_) {
      *error = "kms: cannot create a " + std::to_string(w_) + "x" + std::to_string(h_) + " GBM scanout surface";
      return false;
    }
    // Extensions only when advertised (EGL 1.5 core would do too, but glvnd may give 1.4).
    const char* cext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!has_extension(cext, "EGL_KHR_platform_gbm") && !has_extension(cext, "EGL_MESA_platform_gbm")) {
      *error = "kms: EGL does not offer the GBM platform (EGL_KHR_platform_gbm)";
      return false;
    }
    auto get_platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_platform_display) {
      *error = "kms: EGL lacks eglGetPlatformDisplayEXT";
      return false;
    }
    dpy_ = get_platform_display(EGL_PLATFORM_GBM_KHR, gbm_, nullptr);
    EGLint major = 0, minor = 0;
    if (dpy_ == EGL_NO_DISPLAY || !eglInitialize(dpy_, &major, &minor)) {
      *error = "kms: eglInitialize on the GBM device failed (EGL error 0x" + hex(eglGetError()) + ")";
      dpy_ = EGL_NO_DISPLAY;
      return false;
    }
    if (!eglBindAPI(EGL_OPENGL_ES_API)) {
      *error = "kms: EGL has no OpenGL ES";
      return false;
    }
    const EGLint attrs[] = {
        EGL_SURFACE_TYPE,    EGL_WINDOW_BIT,     EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8,
        EGL_RENDERABLE_TYPE, EGL_OPENGL_ES2_BIT, EGL_NONE};
    EGLint n = 0;
    eglChooseConfig(dpy_, attrs, nullptr, 0, &n);
    std::vector<EGLConfig> cfgs(static_cast<size_t>(n > 0 ? n : 0));
    if (n > 0) eglChooseConfig(dpy_, attrs, cfgs.data(), n, &n);
    EGLConfig cfg = nullptr;
    for (EGLint i = 0; i < n && !cfg; ++i) {  // the config whose visual is the GBM surface's format
      EGLint id = 0;
      if (eglGetConfigAttrib(dpy_, cfgs[i], EGL_NATIVE_VISUAL_ID, &id) && id == GBM_FORMAT_XRGB8888) cfg = cfgs[i];
    }
    if (!cfg) {
      *error = "kms: no EGL config matches the XRGB8888 scanout format";
      return false;
    }
    const EGLint ctx_attrs[] = {EGL_CONTEXT_CLIENT_VERSION, 2, EGL_NONE};
    ctx_ = eglCreateContext(dpy_, cfg, EGL_NO_CONTEXT, ctx_attrs);
    if (ctx_ == EGL_NO_CONTEXT) {
      *error = "kms: cannot create a GLES 2 context (EGL error 0x" + hex(eglGetError()) + ")";
      return false;
    }
    esurf_ = eglCreateWindowSurface(dpy_, cfg, reinterpret_cast<EGLNativeWindowType>(gsurf_), nullptr);
    if (esurf_ == EGL_NO_SURFACE) {
      *error = "kms: cannot create the EGL window surface (EGL error 0x" + hex(eglGetError()) + ")";
      return false;
    }
    if (!make_current()) {
      *error = "kms: eglMakeCurrent failed";
      return false;
    }
    return setup_gl(error);
  }

  bool setup_gl(std::string* error) {
    // Texture row 0 is the frame's top row: t = 0 at the top of the screen (GL's y is up).
    const char* vs =
        "attribute vec2 p; varying vec2 t;\n"
        "void main() { t = vec2(p.x * 0.5 + 0.5, 0.5 - p.y * 0.5); gl_Position = vec4(p, 0.0, 1.0); }\n";
    const char* fs =
        "precision mediump float; varying vec2 t; uniform sampler2D s;\n"
        "void main() { float g = texture2D(s, t).r; gl_FragColor = vec4(g, g, g, 1.0); }\n";
    const GLuint v = compile(GL_VERTEX_SHADER, vs), f = compile(GL_FRAGMENT_SHADER, fs);
    if (!v || !f) {
      *error = "kms: compiling the blit shaders failed";
      return false;
    }
    prog_ = glCreateProgram();
    glAttachShader(prog_, v);
    glAttachShader(prog_, f);
    glBindAttribLocation(prog_, 0, "p");
    glLinkProgram(prog_);
    glDeleteShader(v);
    glDeleteShader(f);
    GLint ok = 0;
    glGetProgramiv(prog_, GL_LINK_STATUS, &ok);
    if (!ok) {
      *error = "kms: linking the blit shaders failed";
      return false;
    }
    glGenTextures(1, &tex_);
    glBindTexture(GL_TEXTURE_2D, tex_);
    // One projector pixel per screen pixel: nearest, never interpolated.
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_LUMINANCE, w_, h_, 0, GL_LUMINANCE, GL_UNSIGNED_BYTE, nullptr);
    glViewport(0, 0, w_, h_);
    if (glGetError() != GL_NO_ERROR) {
      *error = "kms: setting up the blit failed";
      return false;
    }
    return true;
  }

  bool make_current() { return eglMakeCurrent(dpy_, esurf_, esurf_, ctx_) == EGL_TRUE; }

  // Draws the newest frame and queues its flip for the next vblank.
  bool present(std::string* error) {
    have_next_ = false;
    if (!make_current()) {
      *error = "kms: eglMakeCurrent failed";
      return false;
    }
    if (next_lit_) {
      glBindTexture(GL_TEXTURE_2D, tex_);
      glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w_, h_, GL_LUMINANCE, GL_UNSIGNED_BYTE, next_.data());
      static const GLfloat quad[8] = {-1, -1, 1, -1, -1, 1, 1, 1};
      glUseProgram(prog_);
      glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, quad);
      glEnableVertexAttribArray(0);
      glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    } else {
      glClearColor(0, 0, 0, 1);
      glClear(GL_COLOR_BUFFER_BIT);
    }
    if (!eglSwapBuffers(dpy_, esurf_)) {
      *error = "kms: eglSwapBuffers failed (EGL error 0x" + hex(eglGetError()) + ")";
      return false;
    }
    gbm_bo* bo = gbm_surface_lock_front_buffer(gsurf_);
    if (!bo) {
      *error = "kms: no front buffer after the swap";
      return false;
    }
    const uint32_t fb = fb_of(bo);
    if (!fb) {
      gbm_surface_release_buffer(gsurf_, bo);
      *error = std::string("kms: drmModeAddFB failed: ") + std::strerror(errno);
      return false;
    }
    if (!crtc_set_) {
      // The first frame sets the mode (synchronously); every later one flips on vblank.
      if (drmModeSetCrtc(fd_, crtc_, fb, 0, 0, &connector_, 1, &mode_) != 0) {
        const int e = errno;
        gbm_surface_release_buffer(gsurf_, bo);
        *error = "kms: setting mode " + mode_name(mode_) + " on " + cname_ + " failed: " + std::strerror(e) +
                 (e == EACCES || e == EPERM ? " (another DRM master, e.g. a desktop session, holds the device)" : "");
        return false;
      }
      crtc_set_ = true;
      shown_bo_ = bo;
      return true;
    }
    if (drmModePageFlip(fd_, crtc_, fb, DRM_MODE_PAGE_FLIP_EVENT, this) != 0) {
      const int e = errno;
      gbm_surface_release_buffer(gsurf_, bo);
      *error = std::string("kms: page flip failed: ") + std::strerror(e);
      return false;
    }
    queued_bo_ = bo;
    flip_pending_ = true;
    return true;
  }

  bool present_black_now(std::string* error) {
    next_lit_ = false;
    return present(error);
  }

  // One DRM framebuffer per GBM buffer, made on first use and freed with the buffer.
  uint32_t fb_of(gbm_bo* bo) {
    if (void* d = gbm_bo_get_user_data(bo)) return static_cast<uint32_t>(reinterpret_cast<uintptr_t>(d));
    const uint32_t handles[4] = {gbm_bo_get_handle(bo).u32, 0, 0, 0};
    const uint32_t pitches[4] = {gbm_bo_get_stride(bo), 0, 0, 0};
    const uint32_t offsets[4] = {0, 0, 0, 0};
    uint32_t fb = 0;
    if (drmModeAddFB2(fd_, gbm_bo_get_width(bo), gbm_bo_get_height(bo), GBM_FORMAT_XRGB8888, handles, pitches, offsets,
                      &fb, 0) != 0)
      return 0;
    gbm_bo_set_user_data(bo, reinterpret_cast<void*>(static_cast<uintptr_t>(fb)), &KmsDisplay::destroy_fb);
    return fb;
  }
  static void destroy_fb(gbm_bo* bo, void* data) {
    const int fd = gbm_device_get_fd(gbm_bo_get_device(bo));
    drmModeRmFB(fd, static_cast<uint32_t>(reinterpret_cast<uintptr_t>(data)));
  }

  static std::string hex(EGLint e) {
    char b[16];
    std::snprintf(b, sizeof b, "%04x", static_cast<unsigned>(e));
    return b;
  }

  void close_all() {
    if (fd_ >= 0 && dpy_ != EGL_NO_DISPLAY && crtc_set_) {
      // Leave black on the screen: wait out a pending flip (at most a vblank), then flip black.
      for (int i = 0; i < 2 && flip_pending_; ++i) {
        pollfd p{fd_, POLLIN, 0};
        if (::poll(&p, 1, 100) <= 0) break;
        drmEventContext ev{};
        ev.version = 2;
        ev.page_flip_handler = &KmsDisplay::flip_done;
        drmHandleEvent(fd_, &ev);
      }
      std::string e;
      if (!flip_pending_ && present_black_now(&e)) {
        pollfd p{fd_, POLLIN, 0};
        if (flip_pending_ && ::poll(&p, 1, 100) > 0) {
          drmEventContext ev{};
          ev.version = 2;
          ev.page_flip_handler = &KmsDisplay::flip_done;
          drmHandleEvent(fd_, &ev);
        }
      }
    }
    if (dpy_ != EGL_NO_DISPLAY) {
      eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      if (esurf_ != EGL_NO_SURFACE) eglDestroySurface(dpy_, esurf_);
      if (ctx_ != EGL_NO_CONTEXT) eglDestroyContext(dpy_, ctx_);
      eglTerminate(dpy_);
    }
    // Buffers still locked are freed with the surface; their framebuffers go with the fd.
    if (gsurf_) gbm_surface_destroy(gsurf_);
    if (gbm_) gbm_device_destroy(gbm_);
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

  int fd_ = -1;
  int w_ = 0, h_ = 0;
  uint32_t connector_ = 0, crtc_ = 0;
  std::string cname_;
  drmModeModeInfo mode_{};
  gbm_device* gbm_ = nullptr;
  gbm_surface* gsurf_ = nullptr;
  EGLDisplay dpy_ = EGL_NO_DISPLAY;
  EGLContext ctx_ = EGL_NO_CONTEXT;
  EGLSurface esurf_ = EGL_NO_SURFACE;
  GLuint prog_ = 0, tex_ = 0;
  bool crtc_set_ = false, flip_pending_ = false;
  gbm_bo* shown_bo_ = nullptr;   // on screen
  gbm_bo* queued_bo_ = nullptr;  // flip pending to it
  bool have_next_ = false, next_lit_ = false;
  std::vector<uint8_t> next_;
};

}  // namespace

std::unique_ptr<Display> make_kms_display(const Config& c, std::string* error) {
  auto d = std::make_unique<KmsDisplay>();
  if (!d->open(c, error)) return nullptr;
  return d;
}

}  // namespace bimprojd
