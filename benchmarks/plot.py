#!/usr/bin/env python3
"""Plots the CSV files written by the benchmark executables.

Usage: python3 benchmarks/plot.py DIR

Reads the CSV files below from DIR and writes PNG files into DIR. A plot whose CSV is missing
is skipped (with a line on stdout); a CSV that lacks one of its columns, or holds a value that
is not a number where one is expected, is an error (exit status 1). Needs matplotlib (Debian:
python3-matplotlib); nothing else beyond the standard library.

paper_experiment_ground.csv   kind,sigma_px,method,x_m,trials,rms_m,eq17_m
    -> paper_experiment_fig6.png: the paper's Fig. 6 (rows of kind "b"): one panel per
       sigma_px, the RMS ground-point error (solid) and the paper's eq. 17 figure (dashed) of every
       method against the distance X ahead of the camera, log y.
undulating_road_series.csv    road_class,frame,time_s,method,yaw_deg,pitch_deg,roll_deg,
                              height_m,lateral_m
    -> undulating_road_<R>.png for each road class R: height, pitch and roll of every method
       against time, the truth in thick black behind the estimates.
efficiency.csv                sigma_px,outlier_fraction,method,parameter,trials,rmse,
                              sqrt_crlb,ratio
    -> efficiency.png: RMSE / sqrt(CRLB) per method and parameter, against sigma_px without
       outliers (left) and against the outlier fraction at the outliers' sigma (right).

Groups (methods, sigmas, road classes) keep the order in which they first occur in the file.
Each method has one colour in every plot. The efficiency panels switch to a log y axis when a
ratio exceeds 4 (a method that outliers break). A PNG over 150 kB (many noisy lines) is
re-encoded with a 256-colour palette by Pillow, which matplotlib depends on; the PNGs carry no
matplotlib version, and the same CSVs give the same bytes (with the same matplotlib).
"""

import csv
import io
import math
import os
import re
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import ticker
    from matplotlib.lines import Line2D
except ImportError as error:  # pragma: no cover - depends on the machine
    sys.exit(
        "plot.py: cannot import matplotlib (%s); install python3-matplotlib "
        "(apt-get install python3-matplotlib) or run with an interpreter that has it, "
        "e.g. /usr/bin/python3" % error
    )

DPI = 100
SAVE_ARGS = {"dpi": DPI, "metadata": {"Software": None}}
SIZE_LIMIT = 150_000

METHOD_COLORS = {
    "truth": "black",
    "closed_form": "tab:blue",
    "refined": "tab:orange",
    "refined_mount": "tab:red",
    "refined_per_frame": "tab:orange",
    "height_from_row": "tab:green",
    "opencv_static": "tab:purple",
    "opencv_pnp_ippe": "tab:brown",
    "opencv_pnp_iterative": "tab:pink",
    "opencv_pnp_sqpnp": "tab:gray",
}

PARAMETER_COLORS = {
    "yaw": "tab:blue",
    "pitch": "tab:orange",
    "roll": "tab:green",
    "height": "tab:red",
    "lateral": "tab:purple",
}

MARKERS = ["o", "s", "^", "v", "D", "P", "X", "<", ">"]


class PlotError(Exception):
    """A CSV that cannot be plotted: reported, and the exit status is 1."""


def _fallback_colors():
    """The default colour cycle, the colours no fixed name uses first."""
    cycle = [c for c in plt.rcParams["axes.prop_cycle"].by_key().get("color", [])]
    if not cycle:
        cycle = ["tab:olive", "tab:cyan"]
    taken = set(METHOD_COLORS.values()) | set(PARAMETER_COLORS.values())
    named = {"#1f77b4": "tab:blue", "#ff7f0e": "tab:orange", "#2ca02c": "tab:green",
             "#d62728": "tab:red", "#9467bd": "tab:purple", "#8c564b": "tab:brown",
             "#e377c2": "tab:pink", "#7f7f7f": "tab:gray", "#bcbd22": "tab:olive",
             "#17becf": "tab:cyan"}
    free = [c for c in cycle if named.get(c.lower(), c) not in taken]
    return free + [c for c in cycle if c not in free]


_extra_colors = {}


def color_of(name, fixed):
    """The colour of a method (or parameter): fixed, else the next of the default cycle."""
    if name in fixed:
        return fixed[name]
    if name not in _extra_colors:
        palette = _fallback_colors()
        _extra_colors[name] = palette[len(_extra_colors) % len(palette)]
    return _extra_colors[name]


def unique(values):
    """The distinct values in the order they first occur."""
    seen = []
    for v in values:
        if v not in seen:
            seen.append(v)
    return seen


def read_csv(path, columns, numeric):
    """Rows of path as dicts; every name in columns must be in the header, and the columns
    in numeric are converted to float (empty or "nan" -> nan)."""
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise PlotError("%s: empty file (no header line)" % path)
        missing = [c for c in columns if c not in header]
        if missing:
            raise PlotError("%s: missing column%s %s (header: %s)" % (
                path, "s" if len(missing) > 1 else "", ", ".join(missing), ",".join(header)))
        index = {c: header.index(c) for c in columns}
        rows = []
        for line_number, record in enumerate(reader, start=2):
            if not record or all(not field.strip() for field in record):
                continue
            if len(record) < len(header):
                raise PlotError("%s:%d: %d fields, the header has %d" % (
                    path, line_number, len(record), len(header)))
            row = {}
            for c in columns:
                text = record[index[c]].strip()
                if c in numeric:
                    if text == "" or text.lower() in ("nan", "-nan"):
                        row[c] = math.nan
                    else:
                        try:
                            row[c] = float(text)
                        except ValueError:
                            raise PlotError("%s:%d: column %s: not a number: %r" % (
                                path, line_number, c, text))
                else:
                    row[c] = text
            rows.append(row)
    return rows


def finite_xy(points, positive_y=False):
    """points (x, y) sorted by x, without the non-finite (and, on a log axis, y <= 0)."""
    kept = [(x, y) for x, y in points
            if math.isfinite(x) and math.isfinite(y) and (y > 0 or not positive_y)]
    kept.sort(key=lambda p: p[0])
    return [p[0] for p in kept], [p[1] for p in kept]


def save(fig, directory, name):
    """Writes fig as directory/name. A PNG over SIZE_LIMIT bytes (many antialiased lines) is
    re-encoded with a 256-colour palette, which looks the same and is 2-3 times smaller."""
    path = os.path.join(directory, name)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", **SAVE_ARGS)
    plt.close(fig)
    data = buffer.getvalue()
    if len(data) > SIZE_LIMIT:
        try:
            from PIL import Image  # Pillow: a dependency of matplotlib

            image = Image.open(io.BytesIO(data)).convert("RGB")
            palette = image.quantize(colors=256, dither=0)  # dither=0: Image.Dither.NONE
            smaller = io.BytesIO()
            palette.save(smaller, format="png", optimize=True)
            if len(smaller.getvalue()) < len(data):
                data = smaller.getvalue()
        except ImportError:
            pass
    with open(path, "wb") as f:
        f.write(data)
    print("plot.py: wrote %s" % path)


def skipped(name, reason):
    print("plot.py: skipped %s (%s)" % (name, reason))


def fmt(value):
    return "%g" % value


# --- 1. paper_experiment_ground.csv -> paper_experiment_fig6.png ------------------------------

def plot_paper_experiment(directory):
    name, csv_name = "paper_experiment_fig6.png", "paper_experiment_ground.csv"
    path = os.path.join(directory, csv_name)
    if not os.path.isfile(path):
        return skipped(name, "no %s" % csv_name)
    rows = read_csv(path, ["kind", "sigma_px", "method", "x_m", "trials", "rms_m", "eq17_m"],
                    {"sigma_px", "x_m", "trials", "rms_m", "eq17_m"})
    rows = [r for r in rows if r["kind"] == "b"]
    if not rows:
        return skipped(name, "no rows of kind b in %s" % csv_name)
    sigmas = unique(r["sigma_px"] for r in rows)
    methods = unique(r["method"] for r in rows)
    n = len(sigmas)
    if n == 4:
        nrows, ncols = 2, 2
        figsize = (11, 8.5)
    else:
        nrows, ncols = 1, n
        figsize = (min(max(4.2 * n + 1, 7.5), 20), 5.2)
    fig, axes = plt.subplots(nrows, ncols, figsize=figsize, squeeze=False)
    axes = [ax for line in axes for ax in line]
    entries = {}  # (method, "rms" or "eq17") -> the first line drawn
    for k, (ax, sigma) in enumerate(zip(axes, sigmas)):
        here = [r for r in rows if r["sigma_px"] == sigma]
        drawn = False
        for method in methods:
            mine = [r for r in here if r["method"] == method]
            color = color_of(method, METHOD_COLORS)
            x, y = finite_xy([(r["x_m"], r["rms_m"]) for r in mine], positive_y=True)
            if x:
                line, = ax.plot(x, y, "-", marker="o", markersize=3.5, linewidth=1.3,
                                color=color, label="%s (RMS)" % method)
                entries.setdefault((method, "rms"), line)
                drawn = True
            x, y = finite_xy([(r["x_m"], r["eq17_m"]) for r in mine], positive_y=True)
            if x:
                line, = ax.plot(x, y, "--", linewidth=1.3, color=color,
                                label="%s (eq. 17)" % method)
                entries.setdefault((method, "eq17"), line)
                drawn = True
        if drawn:
            ax.set_yscale("log")
        else:
            ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes)
        ax.set_title("σ = %s px" % fmt(sigma))
        ax.set_xlabel("X ahead of the camera (m)")
        if k % ncols == 0:
            ax.set_ylabel("ground-point error (m)")
        ax.grid(True, which="major", alpha=0.35)
        ax.grid(True, which="minor", alpha=0.12)
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.suptitle("Ground-point error against the distance ahead (experiment b)")
    if entries:
        # One column per method: its RMS line above its eq. 17 line.
        shown = [m for m in methods if (m, "rms") in entries or (m, "eq17") in entries]
        blank = Line2D([], [], linestyle="none", label=" ")
        rows = [[entries.get((m, kind), blank) for m in shown] for kind in ("rms", "eq17")]
        rows = [row for row in rows if any(h is not blank for h in row)]
        fig.tight_layout(rect=(0, legend_space(fig, len(rows)), 1, 1))
        grid_legend(fig, rows)
    else:
        fig.tight_layout()
    save(fig, directory, name)


# --- 2. undulating_road_series.csv -> undulating_road_<R>.png ---------------------------------

def plot_undulating_road(directory):
    name, csv_name = "undulating_road_<class>.png", "undulating_road_series.csv"
    path = os.path.join(directory, csv_name)
    if not os.path.isfile(path):
        return skipped(name, "no %s" % csv_name)
    columns = ["road_class", "frame", "time_s", "method", "yaw_deg", "pitch_deg", "roll_deg",
               "height_m", "lateral_m"]
    rows = read_csv(path, columns, set(columns) - {"road_class", "method"})
    if not rows:
        return skipped(name, "no rows in %s" % csv_name)
    panels = [("height_m", "height (m)"), ("pitch_deg", "pitch (°)"), ("roll_deg", "roll (°)")]
    for road_class in unique(r["road_class"] for r in rows):
        here = [r for r in rows if r["road_class"] == road_class]
        methods = unique(r["method"] for r in here)
        fig, axes = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
        for ax, (column, label) in zip(axes, panels):
            for order, method in enumerate(methods):
                x, y = finite_xy([(r["time_s"], r[column]) for r in here if r["method"] == method])
                if not x:
                    continue
                truth = method == "truth"
                ax.plot(x, y, "-", color=color_of(method, METHOD_COLORS),
                        linewidth=2 if truth else 0.8, zorder=1 if truth else 2 + order,
                        label=method)
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.35)
        axes[-1].set_xlabel("time (s)")
        handles, labels = [], []
        for ax in axes:  # a method may have values in some panels only
            for handle, label in zip(*ax.get_legend_handles_labels()):
                if label not in labels:
                    handles.append(handle)
                    labels.append(label)
        fig.suptitle("Class %s road: estimates against the truth" % road_class)
        ncol = legend_columns(labels, 0.95 * fig.get_figwidth())
        legend_rows = -(-len(handles) // ncol)
        fig.tight_layout(rect=(0, 0, 1, 0.93 - 0.026 * (legend_rows - 1)))
        if handles:
            fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.955),
                       ncol=ncol, fontsize="small", frameon=False)
        safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", road_class) or "_"
        save(fig, directory, "undulating_road_%s.png" % safe)


# --- 3. efficiency.csv -> efficiency.png ------------------------------------------------------

def plot_efficiency(directory):
    name, csv_name = "efficiency.png", "efficiency.csv"
    path = os.path.join(directory, csv_name)
    if not os.path.isfile(path):
        return skipped(name, "no %s" % csv_name)
    rows = read_csv(path, ["sigma_px", "outlier_fraction", "method", "parameter", "trials",
                           "rmse", "sqrt_crlb", "ratio"],
                    {"sigma_px", "outlier_fraction", "trials", "rmse", "sqrt_crlb", "ratio"})
    if not rows:
        return skipped(name, "no rows in %s" % csv_name)
    methods = unique(r["method"] for r in rows)
    parameters = unique(r["parameter"] for r in rows)
    cycle = ["-", "--", ":", "-."]
    styles = {m: cycle[i % len(cycle)] for i, m in enumerate(methods)}
    markers = {m: MARKERS[i % len(MARKERS)] for i, m in enumerate(methods)}

    clean = [r for r in rows if r["outlier_fraction"] == 0]
    dirty = [r for r in rows if r["outlier_fraction"] > 0]
    outlier_sigmas = unique(r["sigma_px"] for r in dirty)
    if len(outlier_sigmas) > 1:
        print("plot.py: warning: %s: the outlier rows have several sigma_px (%s); plotting "
              "sigma_px = %s" % (csv_name, ", ".join(fmt(s) for s in outlier_sigmas),
                                 fmt(outlier_sigmas[0])))

    panels = [("clean", clean)] if clean or not dirty else []
    if dirty:
        sigma = outlier_sigmas[0]
        panels.append(("outliers", [
            r for r in rows if r["outlier_fraction"] >= 0 and
            math.isclose(r["sigma_px"], sigma, rel_tol=1e-9, abs_tol=1e-12)]))
    fig, axes = plt.subplots(1, len(panels), figsize=(6.5 * len(panels), 5.6), squeeze=False)
    axes = axes[0]
    for ax, (kind, here) in zip(axes, panels):
        x_column = "sigma_px" if kind == "clean" else "outlier_fraction"
        highest = 0.0
        for method in methods:
            for parameter in parameters:
                mine = [r for r in here if r["method"] == method and r["parameter"] == parameter]
                x, y = finite_xy([(r[x_column], r["ratio"]) for r in mine])
                if not x:
                    continue
                highest = max(highest, max(y))
                ax.plot(x, y, styles[method], marker=markers[method], markersize=3.5,
                        linewidth=1.2, color=color_of(parameter, PARAMETER_COLORS))
        ax.axhline(1.0, color="black", linewidth=1.0, zorder=0)
        ax.axhline(1.15, color="grey", linestyle=":", linewidth=1.2, zorder=0)
        if highest > 4:
            ax.set_yscale("log")  # a method that the outliers break would flatten the others
            ax.yaxis.set_minor_locator(ticker.LogLocator(subs=(2.0, 5.0)))
            ax.yaxis.set_minor_formatter(ticker.FormatStrFormatter("%g"))
            ax.yaxis.set_major_formatter(ticker.FormatStrFormatter("%g"))
        if kind == "clean":
            if any(r["sigma_px"] > 0 for r in here):
                ax.set_xscale("log")
            ax.set_xlabel("σ (px)")
            ax.set_title("without outliers")
        else:
            ax.set_xlabel("outlier fraction")
            ax.set_title("with outliers, σ = %s px" % fmt(outlier_sigmas[0]))
        if not here:
            ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes)
        ax.set_ylabel("RMSE / √CRLB")
        ax.grid(True, which="major", alpha=0.35)
    parameter_handles = [Line2D([], [], color=color_of(p, PARAMETER_COLORS), linewidth=2,
                                label=p) for p in parameters]
    method_handles = [Line2D([], [], color="dimgray", linestyle=styles[m], marker=markers[m],
                             markersize=4, linewidth=1.2, label=m) for m in methods]
    reference_handles = [Line2D([], [], color="black", linewidth=1.0, label="1 (the bound)"),
                         Line2D([], [], color="grey", linestyle=":", linewidth=1.2,
                                label="1.15")]
    fig.suptitle("Efficiency: RMSE against the Cramér–Rao bound")
    legend_rows = [parameter_handles, method_handles, reference_handles]
    fig.tight_layout(rect=(0, legend_space(fig, len(legend_rows)), 1, 1))
    grid_legend(fig, legend_rows)
    save(fig, directory, name)


def legend_columns(labels, width):
    """The most columns a small-font legend of labels can have within width inches (an entry
    takes ~0.7 in + 0.065 in a letter; the legend fills column by column)."""
    for ncol in range(len(labels), 1, -1):
        nrows = -(-len(labels) // ncol)
        columns = [labels[c * nrows:(c + 1) * nrows] for c in range(ncol)]
        if sum(0.7 + 0.065 * max(len(l) for l in column) for column in columns if column) <= width:
            return ncol
    return 1


def legend_space(fig, rows):
    """The fraction of fig's height that a bottom legend of rows rows (small font) takes."""
    return (0.15 + 0.21 * rows) / fig.get_figheight()


def grid_legend(fig, rows):
    """One legend at the bottom of fig, a row per list of handles (colours, line styles,
    reference lines); matplotlib fills a legend column by column, hence the transposition."""
    rows = [row for row in rows if row]
    if not rows:
        return
    ncol = max(len(row) for row in rows)
    blank = Line2D([], [], linestyle="none", label=" ")
    padded = [row + [blank] * (ncol - len(row)) for row in rows]
    handles = [padded[r][c] for c in range(ncol) for r in range(len(padded))]
    fig.legend(handles=handles, loc="lower center", ncol=ncol, fontsize="small",
               frameon=False)


def main(argv):
    if len(argv) != 2 or argv[1] in ("-h", "--help"):
        sys.stderr.write("usage: python3 benchmarks/plot.py DIR\n")
        return 0 if len(argv) == 2 else 2
    directory = argv[1]
    if not os.path.isdir(directory):
        sys.stderr.write("plot.py: %s: no such directory\n" % directory)
        return 1
    status = 0
    for plot in (plot_paper_experiment, plot_undulating_road, plot_efficiency):
        try:
            plot(directory)
        except (PlotError, OSError) as error:
            sys.stderr.write("plot.py: %s\n" % error)
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv))
