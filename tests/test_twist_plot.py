"""twist-plot on small synthetic files written here: every SVG exists and names every series
(SVG is text: the labels are greppable), the numbers it draws match an independent computation,
and a missing or malformed input is a clear error with exit status 1.

    python3 tests/test_twist_plot.py BUILD/bin/twist-plot WORK_DIR

Run by ctest (test twist_plot) with the interpreter CMake found for twist-plot."""

import math
import os
import re
import shutil
import subprocess
import sys
import unittest

SCRIPT, WORK = sys.argv[1], sys.argv[2]


def run(*args):
    return subprocess.run([SCRIPT, *args], capture_output=True, text=True)


def write(path, header, rows):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(header + "\n")
        for r in rows:
            f.write(",".join(repr(v) if isinstance(v, float) else str(v) for v in r) + "\n")


def svg_texts(path):
    """The text of every <text> element (matplotlib escapes &, <, > as entities)."""
    with open(path) as f:
        s = f.read()
    return [t.replace("&amp;", "&").replace("&lt;", "<").replace("&gt;", ">") for t in re.findall(r"<text[^>]*>([^<]*)</text>", s)]


COV = "cxx,cxy,cxz,cyy,cyz,czz"


def make_inputs(root, old_angular_header=False):
    seq, est = os.path.join(root, "seq"), os.path.join(root, "est")
    gt = []
    for i in range(201):  # 1 s at 200 Hz
        t = i * 5_000_000
        s = t * 1e-9
        gt.append((t, s, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0 + 0.5 * math.sin(s), -0.2, 0.1 * s, 0.3, math.cos(3 * s), -0.5))
    write(os.path.join(seq, "groundtruth.csv"), "t_ns,px,py,pz,qx,qy,qz,qw,vx,vy,vz,wx,wy,wz", gt)
    lin, ang, tw = [], [], []
    for i in range(20):  # 20 Hz radar, 2-D: vz unobservable (NaN)
        t = i * 50_000_000
        g = gt[i * 10]
        lin.append((t, g[8] + 0.01, g[9] - 0.02, float("nan"), 1e-4, 0.0, float("nan"), 4e-4, float("nan"), float("nan")))
    for i in range(50):
        t = i * 20_000_000 + 1_000_000
        s = t * 1e-9
        w = (0.3, math.cos(3 * s), -0.5)
        ang.append((t, w[0] + 0.02, w[1] - 0.01, w[2] + 0.03, 4e-4, 0.0, 0.0, 1e-4, 0.0, 9e-4))
    for i in range(101):
        t = i * 10_000_000
        g = gt[i * 2]
        tw.append((t, g[8], g[9], g[10], g[11], g[12] + 0.05, g[13]))
    write(os.path.join(est, "front_linear.csv"), "t_ns,vx,vy,vz," + COV, lin)
    write(os.path.join(est, "front_angular.csv"), ("t_ns,vx,vy,vz," if old_angular_header else "t_ns,wx,wy,wz,") + COV, ang)
    write(os.path.join(est, "twist.csv"), "t_ns,vx,vy,vz,wx,wy,wz", tw)
    return seq, est, lin, ang


class TwistPlot(unittest.TestCase):
    def setUp(self):
        self.root = os.path.join(WORK, self.id().split(".")[-1])
        shutil.rmtree(self.root, ignore_errors=True)

    def tearDown(self):
        shutil.rmtree(self.root, ignore_errors=True)

    def test_eval_plots_name_every_series(self):
        seq, est, lin, ang = make_inputs(self.root)
        out = os.path.join(self.root, "plots")
        r = run("eval", "--seq", seq, "--est", est, "--out", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        for name in ("linear", "angular", "error", "nees"):
            for ext in ("svg", "png"):
                p = os.path.join(out, name + "." + ext)
                self.assertTrue(os.path.getsize(p) > 1000, p)
                self.assertIn("plot: " + p, r.stdout)
        want = {
            "linear": ["ground truth", "front-end (radar)", "back-end (smoother)", "vx [m/s]", "vy [m/s]", "vz [m/s]", "time [s]",
                       "linear velocity v_B: estimate vs ground truth"],
            "angular": ["ground truth", "front-end (events)", "back-end (smoother)", "wx [rad/s]", "wz [rad/s]",
                        "angular velocity w_B: estimate vs ground truth"],
            "error": ["front-end linear", "back-end (smoother) linear", "front-end angular", "back-end (smoother) angular",
                      "|linear error| [m/s]", "|angular error| [rad/s]"],
            "nees": ["chi-square 3 dof 95% band [0.22, 9.35]", "expected NEES (3 dof)", "chi-square 2 dof 95% band [0.05, 7.38]",
                     "expected NEES (2 dof)", "NEES [-] (log)"],
        }
        for name, labels in want.items():
            texts = svg_texts(os.path.join(out, name + ".svg"))
            for label in labels:
                self.assertIn(label, texts, "%s.svg lacks '%s'; it has %s" % (name, label, texts))
        # The NEES legends carry the mean; computed here on their own: the angular front-end's
        # error is (0.02, -0.01, 0.03) against variances (4e-4, 1e-4, 9e-4): 1 + 1 + 1 = 3 for
        # every sample whose ground truth interpolates exactly (w is linear in t for wx, wz but
        # cos for wy, so allow the interpolation's error).
        texts = " ".join(svg_texts(os.path.join(out, "nees.svg")))
        m = re.search(r"NEES angular \(events\), mean ([0-9.]+) \((\d+) samples\)", texts)
        self.assertIsNotNone(m, texts)
        self.assertAlmostEqual(float(m.group(1)), 3.0, delta=0.05)
        self.assertEqual(int(m.group(2)), len(ang))
        # Linear: 2-D radar (vz NaN), error (0.01, -0.02) against (1e-4, 4e-4): 1 + 1 = 2, exact
        # (the estimates sit on ground-truth samples).
        m = re.search(r"NEES linear \(radar\), mean ([0-9.]+) \((\d+) samples\)", texts)
        self.assertIsNotNone(m, texts)
        self.assertAlmostEqual(float(m.group(1)), 2.0, places=2)
        self.assertEqual(int(m.group(2)), len(lin))

    def test_older_angular_header_reads(self):
        seq, est, _, _ = make_inputs(self.root, old_angular_header=True)
        r = run("eval", "--seq", seq, "--est", est, "--out", os.path.join(self.root, "plots"))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("front-end (events)", svg_texts(os.path.join(self.root, "plots", "angular.svg")))

    def test_stress_plot_names_all_nine_series_and_round_ticks(self):
        rates = [1, 2, 5, 10, 20, 30, 40]
        rows = []
        for p in ("flip", "spin", "random"):
            for k, m in enumerate(("TE front (general)", "TE front (paper)", "TE back (loose)")):
                for w in rates:
                    rel = 0.01 * (k + 1) * w / 10
                    rows.append(("room", p, m, float(w), rel * 2.0, rel))
        for w in rates:  # a method that gave no estimate on any sequence
            rows.append(("room", "spin", "radar only", float(w), float("nan"), float("nan")))
        csv = os.path.join(self.root, "stress.csv")
        write(csv, "scene,profile,method,rate_rad_s,ang_ave_rad_s,rel_error", rows)
        r = run("stress", "--csv", csv, "--out", self.root)
        self.assertEqual(r.returncode, 0, r.stderr)
        texts = svg_texts(os.path.join(self.root, "stress.svg"))
        self.assertTrue(os.path.getsize(os.path.join(self.root, "stress.png")) > 1000)
        for p in ("flip", "spin", "random"):
            for m in ("TE front (general)", "TE front (paper)", "TE back (loose)"):
                self.assertIn("%s / %s" % (p, m), texts)
        self.assertIn("spin / radar only (no finite value in room)", texts)
        self.assertIn("scene: room", texts)
        self.assertIn("10% (a method breaks above)", texts)
        self.assertIn("peak angular rate [rad/s] (log)", texts)
        # x ticks: the swept rates; y ticks: evenly spaced by 1, 2, 2.5 or 5 x 10^k, each a multiple
        # of the step (not the hand-drawn plot's -2.1, 14.6, 31.3).
        numbers = [float(t.replace("\u2212", "-")) for t in texts if re.fullmatch(r"[\u2212-]?[0-9.]+", t)]
        self.assertEqual(numbers[:len(rates)], rates, texts)
        y = numbers[len(rates):]
        self.assertGreaterEqual(len(y), 3, texts)
        step = y[1] - y[0]
        mant = step / 10 ** math.floor(math.log10(step))
        self.assertTrue(any(abs(mant - m) < 1e-9 for m in (1, 2, 2.5, 5)), y)
        for a, b in zip(y, y[1:]):
            self.assertAlmostEqual(b - a, step, places=9)
        for v in y:
            self.assertAlmostEqual(v / step, round(v / step), places=9)

    def test_stress_plot_has_a_panel_per_scene(self):
        rows = []
        for scene in ("room", "urban", "road"):
            for p in ("flip", "lissajous"):
                for w in (2, 10, 40):
                    rel = 0.02 * w / 10 if scene != "urban" else 0.7
                    rows.append((scene, p, "TE back (loose)", float(w), rel * 3.0, rel))
        csv = os.path.join(self.root, "stress.csv")
        write(csv, "scene,profile,method,rate_rad_s,ang_ave_rad_s,rel_error", rows)
        r = run("stress", "--csv", csv, "--out", self.root)
        self.assertEqual(r.returncode, 0, r.stderr)
        texts = svg_texts(os.path.join(self.root, "stress.svg"))
        for scene in ("room", "urban", "road"):
            self.assertIn("scene: %s" % scene, texts)
        for p in ("flip", "lissajous"):
            self.assertEqual(texts.count("%s / TE back (loose)" % p), 1, texts)  # one legend for all panels

    def test_missing_and_malformed_inputs_are_errors(self):
        seq, est, _, _ = make_inputs(self.root)
        out = os.path.join(self.root, "plots")
        r = run("eval", "--seq", os.path.join(self.root, "nothere"), "--est", est, "--out", out)
        self.assertEqual(r.returncode, 1)
        self.assertIn("twist-plot: error: %s: file does not exist" % os.path.join(self.root, "nothere", "groundtruth.csv"), r.stderr)
        r = run("eval", "--seq", seq, "--est", os.path.join(self.root, "empty"), "--out", out)
        self.assertEqual(r.returncode, 1)
        self.assertIn("no estimate file", r.stderr)
        with open(os.path.join(est, "twist.csv"), "w") as f:
            f.write("t_ns,vx,vy\n1,2,3\n")
        r = run("eval", "--seq", seq, "--est", est, "--out", out)
        self.assertEqual(r.returncode, 1)
        self.assertIn("twist-plot: error: %s:1: header t_ns,vx,vy lacks the columns" % os.path.join(est, "twist.csv"), r.stderr)
        r = run("stress", "--csv", os.path.join(self.root, "none.csv"), "--out", out)
        self.assertEqual(r.returncode, 1)
        self.assertIn("none.csv: file does not exist", r.stderr)
        self.assertFalse(os.path.exists(os.path.join(out, "stress.svg")))


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
