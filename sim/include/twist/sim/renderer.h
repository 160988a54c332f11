// Headless rendering of a MuJoCo camera: EGL on Mesa's surfaceless platform (no display, no GPU
// needed: llvmpipe), MuJoCo's off-screen buffer, linear luminance and metric depth per pixel.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "twist/calibration.h"
#include "twist/types.h"
#include "twist/io/options_fwd.h"


namespace twist::io {
template <class S>
class Fields;
}

namespace twist::sim {

class World;

struct RendererOptions {
  bool shadows = true;       // shadow map (its size is the model's <quality shadowsize>)
  bool reflections = true;   // reflective materials
  bool skybox = true;        // the scene's skybox texture, if any
  bool keep_rgb = false;     // also return the 8-bit sRGB image
  // Trilinear mip filtering (MuJoCo's default) blends mip levels smoothly as surfaces recede, so
  // intensities change continuously (no spurious events); false picks the nearest level:
  // cheaper on llvmpipe, but brightness jumps where the level switches.
  bool trilinear = true;
  static const io::Fields<RendererOptions>& fields();  // YAML keys, units, comments, checks
  // Missing keys keep their defaults; InputError "file:line: renderer.key: problem".
  static RendererOptions from_yaml(const YAML::Node& n, const std::string& file = "<yaml>",
                                   const std::string& path = "renderer");
  std::string to_yaml() const;  // one-line flow map, read back the same
};

// One rendered image, rows top-down, pixel (0, 0) the top-left one.
struct Frame {
  TimeNs t = 0;
  int width = 0;
  int height = 0;
  std::vector<float> luminance;   // linear luminance in [0, 1] from sRGB-decoded RGB (Rec. 709)
  std::vector<float> depth;       // m, z along the camera axis (not the ray length); +inf: nothing
  std::vector<std::uint8_t> rgb;  // sRGB, 3 bytes a pixel (only with keep_rgb)
  float lum(int x, int y) const { return luminance[static_cast<std::size_t>(y) * width + x]; }
  float z(int x, int y) const { return depth[static_cast<std::size_t>(y) * width + x]; }
};

// Real state: an EGL context and MuJoCo's GPU resources for one model. Not copyable; use from
// one thread at a time (it makes its context current on the calling thread).
class Renderer {
 public:
  // Renders W x H images of `m` (W, H at most the model's offwidth / offheight).
  // Throws std::runtime_error naming the EGL step that failed, or MujocoError.
  Renderer(const mjModel* m, int width, int height, const RendererOptions& o = {});
  // Sized for the world's camera.
  explicit Renderer(const World& w, const RendererOptions& o = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders camera `camera_id` of the state in d (kinematics must be current, e.g. after
  // mj_forward). Depth: z = zn zf / (zf - s (zf - zn)) from the depth-buffer value s, with
  // zn, zf = znear, zfar * model extent.
  void render(const mjModel* m, mjData* d, int camera_id, Frame* out);
  // The world's rig camera at the world's time.
  void render(World& w, Frame* out);

  // Intrinsics of camera `camera_id` at this renderer's size (exactly the rendering's).
  CameraCalibration intrinsics(const mjModel* m, int camera_id) const;
  int width() const { return w_; }
  int height() const { return h_; }
  // "Mesa ... llvmpipe ..." etc.: which OpenGL implementation renders.
  std::string gl_renderer() const { return gl_renderer_; }

 private:
  void make_current() const;
  void release();  // frees MuJoCo's GPU resources and the EGL context (idempotent)
  struct Egl;
  Egl* egl_ = nullptr;
  int w_ = 0;
  int h_ = 0;
  RendererOptions o_;
  mjvScene scn_;
  mjvCamera cam_;
  mjvOption opt_;
  mjrContext con_;
  bool have_scene_ = false;
  bool have_context_ = false;
  std::vector<std::uint8_t> rgb_;
  std::vector<float> raw_depth_;
  float lut_[256];
  std::string gl_renderer_;
  const mjModel* model_ = nullptr;
};

}  // namespace twist::sim
