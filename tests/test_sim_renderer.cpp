// LIBS: twist_sim
// LABELS: sim
// Headless EGL rendering: intrinsics that match the image, metric depth, linear luminance.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <yaml-cpp/yaml.h>

#include "twist/error.h"
#include "twist/sim/renderer.h"
#include "twist/sim/world.h"

namespace twist::sim {
namespace {

// The suite must pass with no display at all (DESIGN section 3: Mesa's surfaceless platform).
const bool kNoDisplay = [] {
  ::unsetenv("DISPLAY");
  ::unsetenv("WAYLAND_DISPLAY");
  return true;
}();

float srgb_decode(int c) {
  const double x = c / 255.0;
  return static_cast<float>(x <= 0.04045 ? x / 12.92 : std::pow((x + 0.055) / 1.055, 2.4));
}

// Camera-frame (OpenCV) point to world, for the world's current pose.
Vec3 camera_to_world(const World& w, const Vec3& p_C) { return w.body_pose_W() * (w.camera_calibration().T_B_S * p_C); }

// Small white emissive spheres on black: nothing else is lit (no lights, headlight off).
std::string spheres_scene(const std::vector<Vec3>& centres, double radius) {
  std::string s = R"(<mujoco><visual><headlight ambient="0 0 0" diffuse="0 0 0" specular="0 0 0"/>
    <global offwidth="346" offheight="260"/><quality numslices="64" numstacks="32"/></visual>
    <asset><material name="glow" emission="1" rgba="1 1 1 1" specular="0" shininess="0"/></asset><worldbody>)";
  for (const auto& c : centres)
    s += "<geom type=\"sphere\" size=\"" + std::to_string(radius) + "\" pos=\"" + std::to_string(c.x()) + " " +
         std::to_string(c.y()) + " " + std::to_string(c.z()) + "\" material=\"glow\"/>";
  return s + "</worldbody></mujoco>";
}

// A known 3-D point projects (u = fx x/z + cx, v = fy y/z + cy) to where it is rendered: the
// intensity centroid of a sphere around it. The centroid of a rasterised disc of radius ~5 px
// is within ~0.1 px of its centre; the perspective shift of a sphere's outline is (r/z)^2 ~ 4e-4
// of its image offset (< 0.05 px): 0.5 px leaves room only for a real error.
TEST(SimRenderer, KnownPointsProjectToTheirRenderedPixel) {
  WorldOptions o;
  o.initial_T_W_B.t = Vec3(0.3, -0.2, 1.0);
  o.initial_T_W_B.q = Quat(Eigen::AngleAxisd(0.4, Vec3(0.1, 0.3, 1).normalized()));
  // Target pixels (some near the corners) at several depths.
  const std::vector<Vec3> targets = {{172.5, 129.5, 2.0}, {40, 30, 2.5},  {300, 230, 1.8},
                                     {60, 215, 3.0},      {310, 40, 2.2}, {120, 100, 4.0}};
  o.scene_xml = "<mujoco><worldbody/></mujoco>";
  World probe(o);
  const CameraCalibration K = probe.camera_calibration();
  std::vector<Vec3> centres;
  for (const auto& t : targets) {
    const double z = t.z();
    centres.push_back(camera_to_world(probe, Vec3((t.x() - K.cx) / K.fx * z, (t.y() - K.cy) / K.fy * z, z)));
  }
  o.scene_xml = spheres_scene(centres, 0.05);
  World w(o);
  Renderer r(w);
  EXPECT_NE(r.gl_renderer().find("llvmpipe"), std::string::npos) << r.gl_renderer();
  Frame f;
  r.render(w, &f);
  ASSERT_EQ(f.width, 346);
  ASSERT_EQ(f.height, 260);
  EXPECT_EQ(f.t, w.time());

  const Pose T_CW = (w.body_pose_W() * K.T_B_S).inverse();
  double lit_total = 0;
  for (float l : f.luminance) lit_total += l;
  double lit_in_windows = 0;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const Vec3 pc = T_CW * centres[i];
    const double u = K.fx * pc.x() / pc.z() + K.cx, v = K.fy * pc.y() / pc.z() + K.cy;
    ASSERT_NEAR(u, targets[i].x(), 1e-9);
    ASSERT_NEAR(v, targets[i].y(), 1e-9);
    double sw = 0, su = 0, sv = 0;
    for (int y = static_cast<int>(v) - 14; y <= static_cast<int>(v) + 14; ++y)
      for (int x = static_cast<int>(u) - 14; x <= static_cast<int>(u) + 14; ++x) {
        if (x < 0 || y < 0 || x >= f.width || y >= f.height) continue;
        const double l = f.lum(x, y);
        sw += l;
        su += l * x;
        sv += l * y;
      }
    ASSERT_GT(sw, 10.0) << "sphere " << i << " not found near (" << u << ", " << v << ")";
    lit_in_windows += sw;
    EXPECT_NEAR(su / sw, u, 0.5) << "sphere " << i;
    EXPECT_NEAR(sv / sw, v, 0.5) << "sphere " << i;
  }
  // Nothing lit elsewhere: the image is the spheres and black.
  EXPECT_NEAR(lit_in_windows, lit_total, 1e-6 * lit_total);
}

// Metric depth: the renderer's z equals the ray cast by mj_ray through the pixel centre,
// direction R_WC (x_n, y_n, 1) so that mj_ray's distance is z itself. Depth precision of the
// 24-bit buffer at z is z^2 / znear 2^-24 = 5e-5 m at 4 m (znear 2 cm). The room has only flat
// geoms (curved ones are drawn as polygons, off by their chord error r (1 - cos(pi / slices))),
// so 1 mm leaves room only for a wrong depth model.
// Pixels next to a silhouette (neighbour rays half a pixel away hit another geom or a depth
// 5% away) are skipped: there rasterisation and ray legitimately pick different surfaces.
void check_depth_against_rays(const char* scene, const Pose& T_W_B, int* checked, double* max_err) {
  WorldOptions o;
  o.scene = scene;
  o.initial_T_W_B = T_W_B;
  World w(o);
  Renderer r(w);
  Frame f;
  r.render(w, &f);
  const CameraCalibration K = w.camera_calibration();
  EXPECT_EQ(r.intrinsics(w.model(), w.camera_id()).fx, K.fx);
  const Pose T_WC = w.body_pose_W() * K.T_B_S;
  const Mat3 R = T_WC.R();
  auto cast = [&](double u, double v, int* geom) {
    const Vec3 d = R * Vec3((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
    return mj_ray(w.model(), w.data(), T_WC.t.data(), d.data(), nullptr, 1, w.rig_body_id(), geom);
  };
  for (int y = 2; y < f.height - 2; y += 5)
    for (int x = 2; x < f.width - 2; x += 5) {
      int g = -1;
      const double z = cast(x, y, &g);
      if (z < 0) {
        EXPECT_TRUE(std::isinf(f.z(x, y))) << x << "," << y;
        continue;
      }
      bool edge = false;
      for (const auto& dd : {Vec2(0.5, 0), Vec2(-0.5, 0), Vec2(0, 0.5), Vec2(0, -0.5)}) {
        int gn = -1;
        const double zn = cast(x + dd.x(), y + dd.y(), &gn);
        if (gn != g || std::abs(zn - z) > 0.05 * z) edge = true;
      }
      if (edge) continue;
      ++*checked;
      *max_err = std::max(*max_err, std::abs(f.z(x, y) - z));
      EXPECT_NEAR(f.z(x, y), z, 1e-3) << scene << " pixel " << x << "," << y << " geom " << g;
    }
}

TEST(SimRenderer, DepthEqualsRayCastAlongPixelRays) {
  int checked = 0;
  double max_err = 0;
  Pose a;
  a.t = Vec3(-1.0, 0.3, 1.2);
  a.q = Quat(Eigen::AngleAxisd(0.35, Vec3::UnitZ()));
  check_depth_against_rays("room", a, &checked, &max_err);
  Pose b;  // pitched down and rolled: floor, crates, walls at a slant
  b.t = Vec3(0.5, -1.0, 2.0);
  b.q = Quat(Eigen::AngleAxisd(-0.6, Vec3::UnitZ()) * Eigen::AngleAxisd(0.5, Vec3::UnitY()) *
             Eigen::AngleAxisd(0.3, Vec3::UnitX()));
  check_depth_against_rays("room", b, &checked, &max_err);
  EXPECT_GT(checked, 5000);
  RecordProperty("max_depth_error_m", std::to_string(max_err));
  std::printf("depth vs mj_ray: %d pixels, max |error| %.3g m\n", checked, max_err);
}

// Luminance is Rec. 709 Y of the sRGB-decoded pixel, exactly, with rows top-down.
TEST(SimRenderer, LuminanceIsLinearFromSrgbAndRowsAreTopDown) {
  WorldOptions o;
  o.initial_T_W_B.t = Vec3(0, 0, 1);
  // Upper half of the view red-ish, lower half blue-ish: two emissive boxes ahead.
  o.scene_xml = R"(<mujoco><visual><headlight ambient="0 0 0" diffuse="0 0 0" specular="0 0 0"/></visual>
    <asset><material name="a" emission="1" rgba="0.8 0.3 0.1 1" specular="0"/>
           <material name="b" emission="1" rgba="0.1 0.4 0.9 1" specular="0"/></asset>
    <worldbody><geom type="box" pos="3 0 2.0" size="0.01 5 1" material="a"/>
               <geom type="box" pos="3 0 0.0" size="0.01 5 1" material="b"/></worldbody></mujoco>)";
  World w(o);
  RendererOptions ro;
  ro.keep_rgb = true;
  Renderer r(w, ro);
  Frame f;
  r.render(w, &f);
  ASSERT_EQ(f.rgb.size(), 3u * f.width * f.height);
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      const std::uint8_t* p = &f.rgb[3 * (static_cast<std::size_t>(y) * f.width + x)];
      const float expect = 0.2126f * srgb_decode(p[0]) + 0.7152f * srgb_decode(p[1]) + 0.0722f * srgb_decode(p[2]);
      ASSERT_NEAR(f.lum(x, y), expect, 1e-6f) << x << "," << y;
    }
  // Top rows see the red box (above the camera's height), bottom rows the blue one.
  const std::uint8_t* top = &f.rgb[3 * (10 * f.width + 170)];
  const std::uint8_t* bottom = &f.rgb[3 * ((f.height - 10) * f.width + 170)];
  EXPECT_NEAR(top[0], 0.8 * 255, 1.5);
  EXPECT_NEAR(top[1], 0.3 * 255, 1.5);
  EXPECT_NEAR(bottom[2], 0.9 * 255, 1.5);
  EXPECT_NEAR(bottom[0], 0.1 * 255, 1.5);
}

TEST(SimRenderer, SeveralRenderersCoexist) {
  WorldOptions o;
  World a(o), b(o);
  Frame fa, fb;
  {
    Renderer ra(a);
    Renderer rb(b);
    ra.render(a, &fa);
    rb.render(b, &fb);
  }
  // Same scene, same pose: the same image; a fresh renderer after both were freed still works.
  EXPECT_EQ(fa.luminance, fb.luminance);
  Renderer rc(a);
  Frame fc;
  rc.render(a, &fc);
  EXPECT_EQ(fc.luminance, fa.luminance);
  double mean = 0;
  for (float l : fa.luminance) mean += l;
  EXPECT_GT(mean / fa.luminance.size(), 0.02);  // the room is lit and textured
}

// Every shipped scene loads, renders with contrast everywhere it is looked at from its flight
// area, and (road) moves its vehicles.
TEST(SimRenderer, ShippedScenesRenderWithContrast) {
  struct View {
    const char* scene;
    Vec3 p;
    double yaw;
  };
  for (const View& v : {View{"room", {-2, 0, 1.2}, 0.2}, View{"urban", {0, -17, 6}, 1.2},
                        View{"indoor", {-15, 0, 1.4}, 0.0}, View{"road", {-120, -3, 1.5}, 0.0}}) {
    WorldOptions o;
    o.scene = v.scene;
    o.initial_T_W_B.t = v.p;
    o.initial_T_W_B.q = Quat(Eigen::AngleAxisd(v.yaw, Vec3::UnitZ()));
    World w(o);
    Renderer r(w);
    Frame f;
    r.render(w, &f);
    double mean = 0, sq = 0;
    int finite = 0;
    for (std::size_t i = 0; i < f.luminance.size(); ++i) {
      mean += f.luminance[i];
      sq += f.luminance[i] * f.luminance[i];
      finite += std::isfinite(f.depth[i]) ? 1 : 0;
    }
    mean /= f.luminance.size();
    const double sd = std::sqrt(sq / f.luminance.size() - mean * mean);
    EXPECT_GT(mean, 0.02) << v.scene;
    EXPECT_GT(sd, 0.02) << v.scene;
    EXPECT_GT(finite, static_cast<int>(f.depth.size() / 3)) << v.scene;
    if (std::string(v.scene) == "road") {
      EXPECT_GE(w.scripted_bodies().size(), 10u);
      const auto& car = w.scripted_bodies().front();
      const Vec3 p0(w.data()->xpos[3 * car.body], w.data()->xpos[3 * car.body + 1], w.data()->xpos[3 * car.body + 2]);
      w.step_to(500000000);
      const Vec3 p1(w.data()->xpos[3 * car.body], w.data()->xpos[3 * car.body + 1], w.data()->xpos[3 * car.body + 2]);
      EXPECT_LT((p1 - p0 - 0.5 * car.v_W).norm(), 1e-9);
      EXPECT_GT(car.v_W.norm(), 5.0);
    }
  }
}

// Coincident faces (a facade plane on its box, a decal on the ground) z-fight once the depth
// buffer's resolution, about z^2 / znear 2^-24, exceeds their gap: the winner then flips from one
// frame to the next and the event converter fires events that no motion explains (on urban they
// were three events in four, and they wrecked the angular velocity). A turn of 1e-4 rad moves the
// image by fx 1e-4 = 0.023 px. Inside a smooth surface (depth continuous around the pixel, in
// both frames) the filtered texture then changes a pixel's log intensity by at most about 0.023
// times its log contrast per pixel (< 0.07 here), so a change above 0.15 (a contrast threshold)
// is flicker. Silhouettes are left out: without anti-aliasing a sub-pixel shift flips a pixel an
// edge crosses, and that is geometry, not flicker. Views look along each street and corridor
// from the trajectories' start poses, where the far facades are.
TEST(SimRenderer, ShippedScenesDoNotFlickerUnderASubPixelTurn) {
  struct View {
    const char* scene;
    Vec3 p;
    double yaw;
  };
  const std::vector<View> views = {
      {"urban", {-40, 17, 5}, 0.0},      {"urban", {-40, 17, 5}, M_PI / 2}, {"urban", {-40, 17, 5}, M_PI},
      {"urban", {-40, 17, 5}, -M_PI / 2}, {"urban", {0, -17, 30}, 0.6},     {"road", {-100, -1.75, 1}, 0.0},
      {"road", {-100, -1.75, 1}, M_PI},  {"road", {60, 1.75, 1}, 0.3},     {"indoor", {-15, 0, 1.4}, 0.0},
      {"indoor", {15, 0, 1.4}, M_PI},    {"room", {0, 0, 1.5}, 0.0},        {"room", {0, 0, 1.5}, 2.0}};
  for (const View& v : views) {
    Frame f[2];
    for (int k = 0; k < 2; ++k) {
      WorldOptions o;
      o.scene = v.scene;
      o.initial_T_W_B.t = v.p;
      o.initial_T_W_B.q = Quat(Eigen::AngleAxisd(v.yaw + k * 1e-4, Vec3::UnitZ()));
      World w(o);
      Renderer r(w);
      r.render(w, &f[k]);
    }
    const int W = f[0].width, H = f[0].height;
    auto smooth = [&](int x, int y) {  // depth within 2% of the pixel's over its 3 x 3, both frames
      for (const Frame& g : f) {
        const double z = g.z(x, y);
        if (!std::isfinite(z)) return false;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            if (!(std::abs(g.z(x + dx, y + dy) - z) < 0.02 * z)) return false;
      }
      return true;
    };
    int flicker = 0, interior = 0;
    for (int y = 1; y + 1 < H; ++y) {
      for (int x = 1; x + 1 < W; ++x) {
        if (!smooth(x, y)) continue;
        ++interior;
        const double d = std::log(f[1].lum(x, y) + 1e-3) - std::log(f[0].lum(x, y) + 1e-3);
        flicker += std::abs(d) > 0.15 ? 1 : 0;
      }
    }
    EXPECT_GT(interior, W * H / 10) << v.scene << " yaw " << v.yaw;
    // A few pixels (0.02%) for rounding ties: the scenes now give at most 11, their coplanar
    // versions gave 1000-1500 on urban and road.
    EXPECT_LE(flicker, W * H / 5000) << v.scene << " from (" << v.p.transpose() << ") yaw " << v.yaw
                                      << ": " << flicker << " of " << interior << " interior pixels flicker";
  }
}

TEST(SimRenderer, OptionsRoundTripAndNearestMipStillRenders) {
  RendererOptions o;
  o.reflections = false;
  o.trilinear = false;
  o.keep_rgb = true;
  const RendererOptions r = RendererOptions::from_yaml(YAML::Load(o.to_yaml()));
  EXPECT_EQ(r.to_yaml(), o.to_yaml());
  EXPECT_THROW(RendererOptions::from_yaml(YAML::Load("{shadow: true}")), InputError);
  World w{WorldOptions{}};
  Renderer tri(w), near(w, r);
  Frame a, b;
  tri.render(w, &a);
  near.render(w, &b);
  // Same geometry (depth identical), close but not identical texture filtering.
  EXPECT_EQ(a.depth, b.depth);
  double diff = 0;
  for (std::size_t i = 0; i < a.luminance.size(); ++i) diff += std::abs(a.luminance[i] - b.luminance[i]);
  EXPECT_GT(diff, 0.0);  // the filter did change
  EXPECT_LT(diff / a.luminance.size(), 0.05);
}

TEST(SimRenderer, BadRequestsAreRefused) {
  World w{WorldOptions{}};
  EXPECT_THROW(Renderer(w.model(), 4000, 3000), std::invalid_argument);
  EXPECT_THROW(Renderer(w.model(), 0, 10), std::invalid_argument);
  EXPECT_THROW(Renderer(nullptr, 10, 10), std::invalid_argument);
  Renderer r(w);
  Frame f;
  EXPECT_THROW(r.render(w.model(), w.data(), -1, &f), std::out_of_range);
  EXPECT_THROW(r.render(w.model(), w.data(), w.model()->ncam, &f), std::out_of_range);
  EXPECT_THROW(r.render(w.model(), w.data(), w.camera_id(), nullptr), std::invalid_argument);
  World other{WorldOptions{}};
  EXPECT_THROW(r.render(other.model(), other.data(), other.camera_id(), &f), std::invalid_argument);
}

}  // namespace
}  // namespace twist::sim
