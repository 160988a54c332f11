#include "twist/eval/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "twist/error.h"
#include "twist/io/text.h"

namespace twist::eval {
namespace {

cv::Scalar bgr(unsigned rgb) { return cv::Scalar(rgb & 0xff, (rgb >> 8) & 0xff, (rgb >> 16) & 0xff); }

struct Panel {
  cv::Rect box;
  double x0, x1, y0, y1;
  bool log_x = false;
  cv::Point map(double x, double y) const {
    const double fx = log_x ? (std::log10(x) - std::log10(x0)) / (std::log10(x1) - std::log10(x0)) : (x - x0) / (x1 - x0);
    const double fy = (y - y0) / (y1 - y0);
    return {box.x + static_cast<int>(std::lround(fx * box.width)),
            box.y + box.height - static_cast<int>(std::lround(fy * box.height))};
  }
};

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.3g", v);
  return b;
}

void draw_frame(cv::Mat& img, const Panel& p, const std::string& ylabel, bool xlabels) {
  cv::rectangle(img, p.box, cv::Scalar(0, 0, 0), 1);
  for (int k = 0; k <= 4; ++k) {
    const double y = p.y0 + (p.y1 - p.y0) * k / 4.0;
    const cv::Point a = p.map(p.x0, y);
    cv::line(img, a, {p.box.x + p.box.width, a.y}, cv::Scalar(225, 225, 225), 1);
    cv::putText(img, fmt(y), {p.box.x - 62, a.y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    if (xlabels) {
      const double x = p.log_x ? std::pow(10.0, std::log10(p.x0) + (std::log10(p.x1) - std::log10(p.x0)) * k / 4.0)
                               : p.x0 + (p.x1 - p.x0) * k / 4.0;
      const cv::Point b = p.map(x, p.y0);
      cv::putText(img, fmt(x), {b.x - 12, b.y + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
  }
  cv::putText(img, ylabel, {p.box.x + 6, p.box.y + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

void polyline(cv::Mat& img, const Panel& p, const std::vector<double>& x, const std::vector<double>& y, const cv::Scalar& c) {
  std::vector<cv::Point> pts;
  auto flush = [&] {
    if (pts.size() >= 2) cv::polylines(img, pts, false, c, 1, cv::LINE_AA);
    if (pts.size() == 1) cv::circle(img, pts[0], 1, c, -1);
    pts.clear();
  };
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(y[i]) || !std::isfinite(x[i]) || (p.log_x && x[i] <= 0)) {
      flush();
      continue;
    }
    pts.push_back(p.map(x[i], std::clamp(y[i], p.y0, p.y1)));
  }
  flush();
}

void legend(cv::Mat& img, int x, int y, const std::vector<std::pair<std::string, unsigned>>& items) {
  for (const auto& [label, rgb] : items) {
    cv::line(img, {x, y - 4}, {x + 24, y - 4}, bgr(rgb), 2);
    cv::putText(img, label, {x + 30, y}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    x += 40 + 9 * static_cast<int>(label.size());
  }
}

void save(const std::filesystem::path& png, const cv::Mat& img) {
  if (png.has_parent_path()) std::filesystem::create_directories(png.parent_path());
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", img, bytes)) throw InputError(png.string(), "", "cannot encode PNG");
  io::write_file_atomic(png, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void range_of(const std::vector<double>& v, double& lo, double& hi) {
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
}

void pad(double& lo, double& hi) {
  if (!(lo <= hi)) lo = 0, hi = 1;
  const double m = std::max(1e-9, 0.05 * (hi - lo));
  lo -= m;
  hi += m;
  if (hi - lo < 1e-6) lo -= 0.5, hi += 0.5;
}

}  // namespace

void plot_axes(const std::filesystem::path& png, const std::string& title, const std::string& unit,
               const std::vector<Curve>& curves) {
  const int W = 1100, H = 820, left = 80, right = 20, top = 50, gapy = 30, ph = (H - top - 40 - 2 * gapy) / 3;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(img, title, {left, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.65, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  double t0 = 1e300, t1 = -1e300;
  for (const auto& c : curves)
    for (TimeNs t : c.data.t) t0 = std::min(t0, ns_to_s(t)), t1 = std::max(t1, ns_to_s(t));
  if (!(t0 < t1)) t0 = 0, t1 = 1;
  const char* axis[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    double lo = 1e300, hi = -1e300;
    std::vector<std::vector<double>> xs(curves.size()), ys(curves.size());
    for (std::size_t c = 0; c < curves.size(); ++c) {
      for (std::size_t i = 0; i < curves[c].data.t.size(); ++i) {
        xs[c].push_back(ns_to_s(curves[c].data.t[i]));
        ys[c].push_back(curves[c].data.v[i][k]);
      }
      range_of(ys[c], lo, hi);
    }
    pad(lo, hi);
    Panel p{cv::Rect(left, top + k * (ph + gapy), W - left - right, ph), t0, t1, lo, hi};
    draw_frame(img, p, std::string(axis[k]) + " [" + unit + "]", k == 2);
    for (std::size_t c = 0; c < curves.size(); ++c) polyline(img, p, xs[c], ys[c], bgr(curves[c].rgb));
  }
  std::vector<std::pair<std::string, unsigned>> items;
  for (const auto& c : curves) items.emplace_back(c.label, c.rgb);
  legend(img, left + 420, 24, items);
  cv::putText(img, "t [s]", {W / 2, H - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  save(png, img);
}

void plot_scalar(const std::filesystem::path& png, const std::string& title, const std::string& ylabel,
                 const std::vector<ScalarCurve>& curves, bool log_x) {
  const int W = 1100, H = 500, left = 80, right = 20, top = 50;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(img, title, {left, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.65, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  double x0 = 1e300, x1 = -1e300, lo = 1e300, hi = -1e300;
  for (const auto& c : curves) {
    range_of(c.t_s, x0, x1);
    range_of(c.y, lo, hi);
  }
  if (!(x0 < x1)) x0 = 0, x1 = 1;
  if (log_x && x0 <= 0) x0 = 1e-3;
  pad(lo, hi);
  lo = std::min(lo, 0.0);
  Panel p{cv::Rect(left, top, W - left - right, H - top - 40), x0, x1, lo, hi, log_x};
  draw_frame(img, p, ylabel, true);
  std::vector<std::pair<std::string, unsigned>> items;
  for (const auto& c : curves) {
    polyline(img, p, c.t_s, c.y, bgr(c.rgb));
    items.emplace_back(c.label, c.rgb);
  }
  legend(img, left + 420, 24, items);
  save(png, img);
}

std::vector<std::filesystem::path> write_evaluation_plots(const std::filesystem::path& dir,
                                                          const std::vector<GroundTruthSample>& gt,
                                                          const io::Estimate& est) {
  constexpr unsigned kGt = 0x000000, kFront = 0x1f77b4, kBack = 0xd62728;
  std::vector<std::filesystem::path> out;
  Series bv, bw;
  if (est.twist) {
    bv = series_of(*est.twist, &TwistSample::v);
    bw = series_of(*est.twist, &TwistSample::w);
  }
  std::vector<Curve> lin{{"ground truth", linear_of(gt), kGt}};
  if (est.front_linear) lin.push_back({"front-end", series_of(*est.front_linear), kFront});
  if (est.twist) lin.push_back({"smoother", bv, kBack});
  plot_axes(dir / "linear.png", "linear velocity v_B", "m/s", lin);
  out.push_back(dir / "linear.png");
  std::vector<Curve> ang{{"ground truth", angular_of(gt), kGt}};
  if (est.front_angular) ang.push_back({"front-end", series_of(*est.front_angular), kFront});
  if (est.twist) ang.push_back({"smoother", bw, kBack});
  plot_axes(dir / "angular.png", "angular velocity w_B", "rad/s", ang);
  out.push_back(dir / "angular.png");

  // |error| over time at the ground-truth samples.
  std::vector<ScalarCurve> err;
  auto add = [&](const std::string& label, const Series& e, const Series& g, unsigned rgb) {
    const auto at = interpolate(e, g.t);
    ScalarCurve c{label, {}, {}, rgb};
    for (std::size_t i = 0; i < g.t.size(); ++i) {
      c.t_s.push_back(ns_to_s(g.t[i]));
      c.y.push_back(at[i] ? (*at[i] - g.v[i]).norm() : nan());
    }
    err.push_back(c);
  };
  const Series gl = linear_of(gt), ga = angular_of(gt);
  if (est.front_linear) add("front lin [m/s]", series_of(*est.front_linear), gl, kFront);
  if (est.front_angular) add("front ang [rad/s]", series_of(*est.front_angular), ga, 0x2ca02c);
  if (est.twist) {
    add("back lin [m/s]", bv, gl, kBack);
    add("back ang [rad/s]", bw, ga, 0x9467bd);
  }
  plot_scalar(dir / "error.png", "error magnitude over time", "|est - gt|", err);
  out.push_back(dir / "error.png");
  return out;
}

}  // namespace twist::eval
