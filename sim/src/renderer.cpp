#include "twist/sim/renderer.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>

#include "twist/sim/mujoco_util.h"
#include "twist/sim/world.h"
#include "twist/io/options.h"

namespace twist::sim {
namespace {

std::string egl_error_text(EGLint e) {
  switch (e) {
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: {
      char buf[16];
      std::snprintf(buf, sizeof(buf), "0x%04x", e);
      return buf;
    }
  }
}

[[noreturn]] void egl_fail(const std::string& step, const std::string& hint = "") {
  throw std::runtime_error("EGL: " + step + " failed (" + egl_error_text(eglGetError()) + ")" +
                           (hint.empty() ? "" : ": " + hint));
}

// One EGL display for the process (Mesa returns the same handle for the same platform anyway);
// counted so that it is terminated only when the last renderer goes.
std::mutex g_display_mutex;
int g_display_users = 0;
EGLDisplay g_display = EGL_NO_DISPLAY;

EGLDisplay acquire_display() {
  std::lock_guard<std::mutex> lock(g_display_mutex);
  if (g_display_users == 0) {
    auto get_platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_platform_display) egl_fail("eglGetProcAddress(eglGetPlatformDisplayEXT)", "no EGL_EXT_platform_base");
    EGLDisplay dpy = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (dpy == EGL_NO_DISPLAY)
      egl_fail("eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA)", "is Mesa's EGL (libegl-mesa0) installed?");
    EGLint major = 0, minor = 0;
    if (!eglInitialize(dpy, &major, &minor)) egl_fail("eglInitialize", "Mesa surfaceless platform unavailable");
    g_display = dpy;
  }
  ++g_display_users;
  return g_display;
}

void release_display() {
  std::lock_guard<std::mutex> lock(g_display_mutex);
  if (--g_display_users == 0) {
    eglTerminate(g_display);
    g_display = EGL_NO_DISPLAY;
  }
}

float srgb_to_linear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

}  // namespace

struct Renderer::Egl {
  EGLDisplay dpy = EGL_NO_DISPLAY;
  EGLContext ctx = EGL_NO_CONTEXT;
};

const io::Fields<RendererOptions>& RendererOptions::fields() {
  using S = RendererOptions;
  static const io::Fields<S> f = io::Fields<S>()
      .value("shadows", &S::shadows, "", "shadow map (size: the model's <quality shadowsize>)")
      .value("reflections", &S::reflections, "", "reflective materials")
      .value("skybox", &S::skybox, "", "the scene's skybox texture, if any")
      .value("keep_rgb", &S::keep_rgb, "", "also return the 8-bit sRGB image")
      .value("trilinear", &S::trilinear, "", "trilinear mip filtering (no intensity jumps between levels)");
  return f;
}

RendererOptions RendererOptions::from_yaml(const YAML::Node& n, const std::string& file, const std::string& path) {
  return io::read_options(fields(), n, file, path);
}

std::string RendererOptions::to_yaml() const { return fields().flow(*this); }

Renderer::Renderer(const World& w, const RendererOptions& o)
    : Renderer(w.model(), w.options().camera.width, w.options().camera.height, o) {}

Renderer::Renderer(const mjModel* m, int width, int height, const RendererOptions& o)
    : w_(width), h_(height), o_(o), model_(m) {
  install_mujoco_handlers();
  if (!m) throw std::invalid_argument("Renderer: no model");
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("Renderer: image size " + std::to_string(width) + "x" + std::to_string(height) +
                                " must be positive");
  if (width > m->vis.global.offwidth || height > m->vis.global.offheight)
    throw std::invalid_argument("Renderer: image " + std::to_string(width) + "x" + std::to_string(height) +
                                " exceeds the model's off-screen buffer " + std::to_string(m->vis.global.offwidth) +
                                "x" + std::to_string(m->vis.global.offheight) +
                                " (set <visual><global offwidth offheight/>)");
  for (int i = 0; i < 256; ++i) lut_[i] = srgb_to_linear(static_cast<float>(i) / 255.0f);

  egl_ = new Egl;
  try {
    egl_->dpy = acquire_display();
  } catch (...) {
    delete egl_;
    egl_ = nullptr;
    throw;
  }
  try {
    const EGLint cfg_attr[] = {EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8,
                               EGL_DEPTH_SIZE, 24, EGL_STENCIL_SIZE, 8, EGL_COLOR_BUFFER_TYPE, EGL_RGB_BUFFER,
                               EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig cfg = nullptr;
    EGLint n = 0;
    if (!eglChooseConfig(egl_->dpy, cfg_attr, &cfg, 1, &n) || n < 1) egl_fail("eglChooseConfig", "no RGBA8 + depth24 config");
    if (!eglBindAPI(EGL_OPENGL_API)) egl_fail("eglBindAPI(EGL_OPENGL_API)");
    // MuJoCo 2.2 draws with the fixed-function pipeline: compatibility profile.
    const EGLint ctx_attr[] = {EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT, EGL_NONE};
    egl_->ctx = eglCreateContext(egl_->dpy, cfg, EGL_NO_CONTEXT, ctx_attr);
    if (egl_->ctx == EGL_NO_CONTEXT) egl_fail("eglCreateContext", "no desktop OpenGL compatibility context");
    make_current();
    if (const GLubyte* s = glGetString(GL_RENDERER)) gl_renderer_ = reinterpret_cast<const char*>(s);

    mjv_defaultScene(&scn_);
    mjv_defaultCamera(&cam_);
    mjv_defaultOption(&opt_);
    mjr_defaultContext(&con_);
    mjv_makeScene(m, &scn_, m->ngeom + 1000);
    have_scene_ = true;
    mjr_makeContext(m, &con_, mjFONTSCALE_50);
    have_context_ = true;
    mjr_setBuffer(mjFB_OFFSCREEN, &con_);
    if (con_.currentBuffer != mjFB_OFFSCREEN) throw std::runtime_error("Renderer: MuJoCo has no off-screen buffer");
    if (!o_.trilinear) {
      for (int i = 0; i < con_.ntexture; ++i) {
        const GLenum target = con_.textureType[i] == mjTEXTURE_2D ? GL_TEXTURE_2D : GL_TEXTURE_CUBE_MAP;
        glBindTexture(target, con_.texture[i]);
        glTexParameteri(target, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_NEAREST);
      }
      glBindTexture(GL_TEXTURE_2D, 0);
    }
  } catch (...) {
    release();
    throw;
  }
  // No sites, no decorations: the camera sees the scene's geometry only.
  for (int i = 0; i < mjNGROUP; ++i) opt_.sitegroup[i] = 0;
  scn_.flags[mjRND_SHADOW] = o_.shadows;
  scn_.flags[mjRND_REFLECTION] = o_.reflections;
  scn_.flags[mjRND_SKYBOX] = o_.skybox;
  cam_.type = mjCAMERA_FIXED;
  rgb_.resize(static_cast<std::size_t>(3) * w_ * h_);
  raw_depth_.resize(static_cast<std::size_t>(w_) * h_);
}

Renderer::~Renderer() { release(); }

void Renderer::release() {
  if (!egl_) return;
  if (egl_->ctx != EGL_NO_CONTEXT) {
    eglMakeCurrent(egl_->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, egl_->ctx);
    if (have_context_) mjr_freeContext(&con_);
    if (have_scene_) mjv_freeScene(&scn_);
    eglMakeCurrent(egl_->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(egl_->dpy, egl_->ctx);
  }
  have_context_ = have_scene_ = false;
  if (egl_->dpy != EGL_NO_DISPLAY) release_display();
  delete egl_;
  egl_ = nullptr;
}

void Renderer::make_current() const {
  if (eglGetCurrentContext() == egl_->ctx) return;
  if (!eglMakeCurrent(egl_->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, egl_->ctx))
    egl_fail("eglMakeCurrent(no surface)", "needs EGL_KHR_surfaceless_context");
}

CameraCalibration Renderer::intrinsics(const mjModel* m, int camera_id) const {
  if (camera_id < 0 || camera_id >= m->ncam)
    throw std::out_of_range("Renderer: camera id " + std::to_string(camera_id) + " not in the model");
  return pinhole_from_fovy(w_, h_, m->cam_fovy[camera_id]);
}

void Renderer::render(World& w, Frame* out) {
  render(w.model(), w.data(), w.camera_id(), out);
  out->t = w.time();
}

void Renderer::render(const mjModel* m, mjData* d, int camera_id, Frame* out) {
  if (m != model_) throw std::invalid_argument("Renderer: rendering a model other than the one it was made for");
  if (!d || !out) throw std::invalid_argument("Renderer: null data or frame");
  if (camera_id < 0 || camera_id >= m->ncam)
    throw std::out_of_range("Renderer: camera id " + std::to_string(camera_id) + " not in the model");
  make_current();
  mjr_setBuffer(mjFB_OFFSCREEN, &con_);
  cam_.fixedcamid = camera_id;
  mjv_updateScene(m, d, &opt_, nullptr, &cam_, mjCAT_ALL, &scn_);
  const mjrRect vp = {0, 0, w_, h_};
  mjr_render(vp, &scn_, &con_);
  mjr_readPixels(rgb_.data(), raw_depth_.data(), vp, &con_);

  out->t = static_cast<TimeNs>(std::llround(d->time * 1e9));
  out->width = w_;
  out->height = h_;
  const std::size_t n = static_cast<std::size_t>(w_) * h_;
  out->luminance.resize(n);
  out->depth.resize(n);
  if (o_.keep_rgb) out->rgb.resize(3 * n);
  else out->rgb.clear();

  // Depth buffer value s in [0, 1] to the camera's z: the inverse of OpenGL's perspective map,
  //   z = zn zf / (zf - s (zf - zn)),  zn, zf = znear, zfar * extent.
  const double extent = m->stat.extent;
  const double zn = m->vis.map.znear * extent;
  const double zf = m->vis.map.zfar * extent;
  const float inf = std::numeric_limits<float>::infinity();
  for (int gy = 0; gy < h_; ++gy) {
    const int y = h_ - 1 - gy;  // OpenGL rows are bottom-up
    const std::uint8_t* src = rgb_.data() + static_cast<std::size_t>(3) * w_ * gy;
    const float* ds = raw_depth_.data() + static_cast<std::size_t>(w_) * gy;
    float* lum = out->luminance.data() + static_cast<std::size_t>(w_) * y;
    float* dep = out->depth.data() + static_cast<std::size_t>(w_) * y;
    for (int x = 0; x < w_; ++x) {
      // Rec. 709 / sRGB primaries: Y = 0.2126 R + 0.7152 G + 0.0722 B on linear values.
      lum[x] = 0.2126f * lut_[src[3 * x]] + 0.7152f * lut_[src[3 * x + 1]] + 0.0722f * lut_[src[3 * x + 2]];
      const double s = ds[x];
      dep[x] = s >= 1.0 ? inf : static_cast<float>(zn * zf / (zf - s * (zf - zn)));
    }
    if (o_.keep_rgb)
      std::copy(src, src + 3 * w_, out->rgb.data() + static_cast<std::size_t>(3) * w_ * y);
  }
}

}  // namespace twist::sim
