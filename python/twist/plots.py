#!/usr/bin/env python3
"""Plots of twist's files with matplotlib (SVG and PNG).

    twist-plot eval --seq SEQ --est EST --out DIR   velocity vs ground truth, error, NEES
    twist-plot stress --csv stress.csv --out DIR    relative angular error vs peak rate

Reads the files of DESIGN section 4 with numpy: a sequence's groundtruth.csv and an estimate
folder's front_linear.csv, front_angular.csv (wx,wy,wz or the older vx,vy,vz header) and
twist.csv, or the stress.csv of `twist-bench stress`. Imports nothing compiled of twist, so it
runs alone (build/bin/twist-plot is this file under the interpreter CMake found). Prints
"plot: FILE" for every file written; a missing or malformed input is "twist-plot: error: ..."
and exit status 1; matplotlib or numpy missing is exit status 3.
"""

import argparse
import os
import sys

try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")  # files only, no display
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FixedLocator, MaxNLocator, NullLocator, ScalarFormatter
except ImportError as e:  # pragma: no cover - depends on the machine
    sys.stderr.write("twist-plot: error: %s (install python3-matplotlib and python3-numpy)\n" % e)
    sys.exit(3)

# Text stays text in the SVGs (searchable, and what the tests read); files do not change from
# one run to the next (no date, fixed ids).
matplotlib.rcParams.update({
    "svg.fonttype": "none",
    "svg.hashsalt": "twist",
    "figure.dpi": 100,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "legend.fontsize": 8,
    "axes.titlesize": 10,
})

# chi-square quantiles (2.5% and 97.5%) by degrees of freedom: the 95% band of one NEES sample of
# a consistent estimator (scipy.stats.chi2.ppf([0.025, 0.975], k)).
CHI2_95 = {1: (0.000982, 5.024), 2: (0.0506, 7.378), 3: (0.2158, 9.348)}

GT_STYLE = dict(color="black", lw=2.4, alpha=0.45)  # wide and light: the estimates drawn over it stay visible
FRONT_STYLE = dict(color="tab:blue", lw=0, marker=".", ms=3)
BACK_STYLE = dict(color="tab:red", lw=1.0)


class InputError(Exception):
    """A file that is missing or not what it should be: 'FILE: problem'."""


def read_table(path, required):
    """The CSV at `path` as {column: float array}; its header must hold `required` (a list of
    alternatives: the first one that the header holds is used, mapped to the first's names)."""
    if not os.path.isfile(path):
        raise InputError("%s: file does not exist" % path)
    with open(path) as f:
        header = f.readline().strip().split(",")
    names = None
    for alt in required:
        if all(c in header for c in alt):
            names = alt
            break
    if names is None:
        raise InputError("%s:1: header %s lacks the columns %s" % (path, ",".join(header), ",".join(required[0])))
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as e:
        raise InputError("%s: not a table of numbers: %s" % (path, e))
    if data.size and data.shape[1] != len(header):
        raise InputError("%s: %d columns in the header, %d in the rows" % (path, len(header), data.shape[1]))
    if data.size == 0:
        data = np.zeros((0, len(header)))
    cols = {h: data[:, i] for i, h in enumerate(header)}
    if "t_ns" in cols:
        cols["t_ns"] = np.loadtxt(path, delimiter=",", skiprows=1, usecols=0, dtype=np.int64, ndmin=1) if len(data) else np.zeros(0, np.int64)
    return {canon: cols[c] for canon, c in zip(required[0], names)} | {h: cols[h] for h in header if h not in names}


def vec(cols, names):
    return np.column_stack([cols[n] for n in names]) if len(cols[names[0]]) else np.zeros((0, 3))


def read_estimate(est):
    """Front-end and smoother series of an estimate folder (None where a file is absent)."""
    out = {}
    cov = ["cxx", "cxy", "cxz", "cyy", "cyz", "czz"]
    for key, f, names in (("front_lin", "front_linear.csv", [["t_ns", "vx", "vy", "vz"] + cov]),
                          ("front_ang", "front_angular.csv", [["t_ns", "wx", "wy", "wz"] + cov, ["t_ns", "vx", "vy", "vz"] + cov])):
        p = os.path.join(est, f)
        if os.path.isfile(p):
            c = read_table(p, names)
            v = names[0][1:4]
            C = np.zeros((len(c["t_ns"]), 3, 3))
            for (i, j), n in zip(((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)), cov):
                C[:, i, j] = C[:, j, i] = c[n]
            out[key] = (c["t_ns"], vec(c, v), C)
    p = os.path.join(est, "twist.csv")
    if os.path.isfile(p):
        axes6 = ["vx", "vy", "vz", "wx", "wy", "wz"]
        c = read_table(p, [["t_ns"] + axes6])
        # The smoother's 6x6 covariance (cvxvx, cvxvy, ..., cwzwz), absent in older files.
        C = None
        pairs = [(i, j) for i in range(6) for j in range(i, 6)]
        if all("c" + axes6[i] + axes6[j] in c for i, j in pairs):
            C = np.zeros((len(c["t_ns"]), 6, 6))
            for i, j in pairs:
                C[:, i, j] = C[:, j, i] = c["c" + axes6[i] + axes6[j]]
        out["back_lin"] = (c["t_ns"], vec(c, axes6[:3]), None if C is None else C[:, :3, :3])
        out["back_ang"] = (c["t_ns"], vec(c, axes6[3:]), None if C is None else C[:, 3:, 3:])
    if not out:
        raise InputError("%s: no estimate file (front_linear.csv, front_angular.csv, twist.csv)" % est)
    return out


def interpolate(t, v, at, max_gap_factor=3.0):
    """v (n x 3) at the times `at`, linearly, as twist-eval does: NaN outside [t0, tn] and across
    a gap longer than max_gap_factor x the median spacing."""
    out = np.full((len(at), 3), np.nan)
    if len(t) == 0:
        return out
    if len(t) == 1:
        out[at == t[0]] = v[0]
        return out
    gap = max_gap_factor * np.median(np.diff(t))
    j = np.clip(np.searchsorted(t, at, side="right") - 1, 0, len(t) - 2)
    t0, t1 = t[j].astype(float), t[j + 1].astype(float)
    a = np.where(t1 > t0, (at - t0) / np.where(t1 > t0, t1 - t0, 1.0), 0.0)
    val = (1 - a)[:, None] * v[j] + a[:, None] * v[j + 1]
    exact = at == t[j]
    val[exact] = v[j[exact]]
    exact1 = at == t[j + 1]
    val[exact1] = v[j[exact1] + 1]
    ok = (at >= t[0]) & (at <= t[-1]) & ((t1 - t0 <= gap) | exact | exact1)
    out[ok] = val[ok]
    return out


def nice_axis(ax, x=True):
    """Round-number ticks (1, 2, 2.5, 5 x 10^k)."""
    if x:
        ax.xaxis.set_major_locator(MaxNLocator(nbins=8, steps=[1, 2, 2.5, 5, 10]))
    if ax.get_yscale() == "linear":
        ax.yaxis.set_major_locator(MaxNLocator(nbins=6, steps=[1, 2, 2.5, 5, 10]))


def save(fig, out, name, written):
    for ext in ("svg", "png"):
        p = os.path.join(out, name + "." + ext)
        tmp = p + ".partial." + ext  # matplotlib picks the format from the extension
        fig.savefig(tmp, format=ext, metadata={"Date": None} if ext == "svg" else {"Software": None},
                    bbox_inches="tight", dpi=110)
        os.replace(tmp, p)
        written.append(p)
    plt.close(fig)


def time_axis(series):
    """The origin of the time axis (the first time of any series, ns) and the axis label."""
    firsts = [s[0][0] for s in series if s is not None and len(s[0])]
    t0 = int(min(firsts)) if firsts else 0
    return t0, "time [s]" if t0 == 0 else "time [s] since t_ns = %d" % t0


def plot_axes(out, name, title, unit, comps, gt, parts, written):
    """Three panels (x, y, z): ground truth and each estimate part."""
    t0, xlabel = time_axis([gt] + [p[1] for p in parts])
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for k, ax in enumerate(axes):
        ax.plot((gt[0] - t0) * 1e-9, gt[1][:, k], label="ground truth", **GT_STYLE)
        for label, (t, v, _), style in parts:
            ax.plot((t - t0) * 1e-9, v[:, k], label=label, **style)
        ax.set_ylabel("%s [%s]" % (comps[k], unit))
        nice_axis(ax)
    axes[0].set_title(title)
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), markerscale=3)
    axes[-1].set_xlabel(xlabel)
    save(fig, out, name, written)


def error_norm(est, gt):
    """|est - gt| at the ground-truth times, components NaN in the estimate left out; NaN
    where the estimate does not cover."""
    e = interpolate(est[0], est[1], gt[0]) - gt[1]
    covered = ~np.all(np.isnan(e), axis=1)
    n = np.sqrt(np.nansum(e * e, axis=1))
    n[~covered] = np.nan
    return n


def nees(est, gt):
    """e^T C^-1 e of each estimate over its observable components (finite value and
    positive variance), ground truth interpolated at its time; and the number of components."""
    t, v, C = est
    g = interpolate(gt[0], gt[1], t)
    vals, dofs, ts = [], [], []
    for i in range(len(t)):
        if np.any(np.isnan(g[i])):
            continue
        idx = [k for k in range(3) if np.isfinite(v[i, k]) and np.isfinite(C[i, k, k]) and C[i, k, k] > 0]
        if not idx:
            continue
        e = v[i, idx] - g[i, idx]
        P = C[i][np.ix_(idx, idx)]
        try:
            vals.append(float(e @ np.linalg.solve(P, e)))
        except np.linalg.LinAlgError:
            continue
        dofs.append(len(idx))
        ts.append(t[i])
    return np.array(ts, dtype=np.int64), np.array(vals), np.array(dofs, dtype=int)


def plot_eval(seq, est_dir, out):
    gtc = read_table(os.path.join(seq, "groundtruth.csv"),
                     [["t_ns", "px", "py", "pz", "qx", "qy", "qz", "qw", "vx", "vy", "vz", "wx", "wy", "wz"]])
    if len(gtc["t_ns"]) == 0:
        raise InputError("%s:2: no ground-truth samples" % os.path.join(seq, "groundtruth.csv"))
    gl = (gtc["t_ns"], vec(gtc, ["vx", "vy", "vz"]))
    ga = (gtc["t_ns"], vec(gtc, ["wx", "wy", "wz"]))
    est = read_estimate(est_dir)
    os.makedirs(out, exist_ok=True)
    written = []

    for kind, gt, comps, unit, title, front_label in (
            ("linear", gl, ("vx", "vy", "vz"), "m/s", "linear velocity v_B: estimate vs ground truth", "front-end (radar)"),
            ("angular", ga, ("wx", "wy", "wz"), "rad/s", "angular velocity w_B: estimate vs ground truth", "front-end (events)")):
        short = kind[:3]
        parts = []
        if "front_" + short in est:
            parts.append((front_label, est["front_" + short], FRONT_STYLE))
        if "back_" + short in est:
            parts.append(("back-end (smoother)", est["back_" + short], BACK_STYLE))
        plot_axes(out, kind, title, unit, comps, gt, parts, written)

    # |error| over time: linear and angular panels, front-end and back-end.
    t0, xlabel = time_axis([gl])
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for ax, short, gt, unit, name in ((axes[0], "lin", gl, "m/s", "linear"), (axes[1], "ang", ga, "rad/s", "angular")):
        for part, label, style in (("front_", "front-end", dict(color="tab:blue", lw=0.8)),
                                   ("back_", "back-end (smoother)", dict(color="tab:red", lw=1.0))):
            if part + short in est:
                ax.plot((gt[0] - t0) * 1e-9, error_norm(est[part + short], gt), label="%s %s" % (label, name), **style)
        ax.set_ylabel("|%s error| [%s]" % (name, unit))
        ax.set_ylim(bottom=0)
        nice_axis(ax)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axes[0].set_title("error magnitude over time |estimate - ground truth|")
    axes[-1].set_xlabel(xlabel)
    save(fig, out, "error", written)

    # NEES of the front-ends' covariances, and of the smoother's where twist.csv has them.
    fronts = [(k, g, n) for k, g, n in (("front_lin", gl, "linear (radar)"), ("front_ang", ga, "angular (events)"),
                                        ("back_lin", gl, "linear (smoother)"), ("back_ang", ga, "angular (smoother)"))
              if k in est and est[k][2] is not None]
    if fronts:
        fig, axes = plt.subplots(len(fronts), 1, figsize=(9, 3.2 * len(fronts)), sharex=True, squeeze=False)
        axes = axes[:, 0]
        for ax, (key, gt, name) in zip(axes, fronts):
            t, val, dof = nees(est[key], gt)
            k = int(np.bincount(dof).argmax()) if len(dof) else 3
            lo, hi = CHI2_95[k]
            ax.axhspan(lo, hi, color="tab:green", alpha=0.15, label="chi-square %d dof 95%% band [%.2f, %.2f]" % (k, lo, hi))
            ax.axhline(k, color="tab:green", lw=1.0, ls="--", label="expected NEES (%d dof)" % k)
            if len(t):
                ax.plot((t - t0) * 1e-9, val, ".", ms=3, color="tab:blue",
                        label="NEES %s, mean %.2f (%d samples)" % (name, val.mean(), len(val)))
                inside = np.mean((val >= lo) & (val <= hi)) * 100
                ax.set_title("NEES, %s: %.0f%% of samples in the band" % (name, inside))
            else:
                ax.set_title("NEES, %s: no sample covered by ground truth" % name)
            ax.set_yscale("log")
            ax.set_ylabel("NEES [-] (log)")
            nice_axis(ax)
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), markerscale=3)
        axes[-1].set_xlabel(xlabel)
        save(fig, out, "nees", written)
    return written


def plot_stress(csv, out):
    """Relative angular error vs peak rate: one panel per scene, one line per profile and method
    (every one in the legend), log x when the sweep spans a decade or more."""
    if not os.path.isfile(csv):
        raise InputError("%s: file does not exist" % csv)
    with open(csv) as f:
        header = f.readline().strip().split(",")
        want = ["scene", "profile", "method", "rate_rad_s", "ang_ave_rad_s", "rel_error"]
        if header != want:
            raise InputError("%s:1: header is %s, expected %s" % (csv, ",".join(header), ",".join(want)))
        rows = []
        for n, line in enumerate(f, start=2):
            if not line.strip():
                continue
            c = line.rstrip("\n").split(",")
            if len(c) != len(want):
                raise InputError("%s:%d: expected %d columns, found %d" % (csv, n, len(want), len(c)))
            try:
                rows.append((c[0], c[1], c[2], float(c[3]), float(c[4]), float(c[5])))
            except ValueError:
                raise InputError("%s:%d: not a number in '%s'" % (csv, n, line.strip()))
    if not rows:
        raise InputError("%s: no rows" % csv)
    series = {}
    for scene, profile, method, rate, _, rel in rows:
        series.setdefault((scene, profile, method), []).append((rate, 100 * rel))
    scenes = list(dict.fromkeys(r[0] for r in rows))  # in the sweep's order
    profiles = sorted({k[1] for k in series})
    methods = sorted({k[2] for k in series})
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    styles = ["-", "--", ":", "-."]
    markers = ["o", "s", "^", "D", "v"]
    rates = sorted({r[3] for r in rows})
    # One panel per scene; colour = profile, line style and marker = estimator, the same in every
    # panel, so one legend names every series of every panel.
    cols = min(len(scenes), 2)
    nrows = (len(scenes) + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(6.5 * cols + 3, 4.2 * nrows), squeeze=False, sharey=True)
    handles = {}
    for i, scene in enumerate(scenes):
        ax = axes[i // cols][i % cols]
        for (sc, profile, method), pts in sorted(series.items()):
            if sc != scene:
                continue
            pts.sort()
            pi, mi = profiles.index(profile), methods.index(method)
            ys = [p[1] for p in pts]
            h, = ax.plot([p[0] for p in pts], ys, color=colours[pi % len(colours)], ls=styles[mi % len(styles)],
                         marker=markers[mi % len(markers)], ms=4)
            label = "%s / %s" % (profile, method)
            if not any(np.isfinite(y) for y in ys):
                label += " (no finite value in %s)" % scene  # no estimate, or no rotation: still named
            handles.setdefault(label, h)
        line = ax.axhline(10, color="grey", lw=0.8, ls="--")
        handles.setdefault("10% (a method breaks above)", line)
        if rates[0] > 0 and rates[-1] / rates[0] >= 10:
            ax.set_xscale("log")
            ax.xaxis.set_major_locator(FixedLocator(rates))  # the swept rates, as round as they are
            ax.xaxis.set_major_formatter(ScalarFormatter())
            ax.xaxis.set_minor_locator(NullLocator())
        else:
            nice_axis(ax, x=True)
        ax.yaxis.set_major_locator(MaxNLocator(nbins=8, steps=[1, 2, 2.5, 5, 10]))
        ax.set_ylim(bottom=0)
        ax.set_title("scene: %s" % scene)
        ax.set_xlabel("peak angular rate [rad/s]" + (" (log)" if ax.get_xscale() == "log" else ""))
        if i % cols == 0:
            ax.set_ylabel("relative angular error [%]\n(AVE / mean |w_gt|)")
    for j in range(len(scenes), nrows * cols):
        axes[j // cols][j % cols].set_visible(False)
    fig.suptitle("stress sweep: relative angular error vs peak rate")
    fig.legend(list(handles.values()), list(handles.keys()), loc="upper left", bbox_to_anchor=(0.995, 0.93),
               title="profile / estimator")
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    os.makedirs(out, exist_ok=True)
    written = []
    save(fig, out, "stress", written)
    return written


def main(argv=None):
    ap = argparse.ArgumentParser(prog="twist-plot", description="matplotlib plots of twist sequences and estimates")
    sub = ap.add_subparsers(dest="cmd", required=True)
    e = sub.add_parser("eval", help="velocity vs ground truth per axis, error over time, NEES")
    e.add_argument("--seq", required=True, help="sequence folder (groundtruth.csv)")
    e.add_argument("--est", required=True, help="estimate folder (front_linear.csv, front_angular.csv, twist.csv)")
    e.add_argument("--out", required=True, help="folder for the SVG and PNG files")
    s = sub.add_parser("stress", help="relative angular error vs peak rate (twist-bench stress's stress.csv)")
    s.add_argument("--csv", required=True, help="stress.csv")
    s.add_argument("--out", required=True, help="folder for stress.svg and stress.png")
    a = ap.parse_args(argv)
    try:
        written = plot_eval(a.seq, a.est, a.out) if a.cmd == "eval" else plot_stress(a.csv, a.out)
    except (InputError, OSError) as err:
        sys.stderr.write("twist-plot: error: %s\n" % err)
        return 1
    for p in written:
        print("plot: " + p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
