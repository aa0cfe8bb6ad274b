#!/usr/bin/env python3
"""The plots of a groundcal report (groundcal report, groundcal calibrate): from a result file,
pose.png (yaw, pitch, roll, height and lateral per frame, with their 1-sigma bands, and the mount
with its own where the result has one) and residuals.png (the histogram of the frames' residual
RMS). Usage: report_plots.py RESULT.json OUT_DIR"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

NAMES = [("yaw", "yaw (deg)"), ("pitch", "pitch (deg)"), ("roll", "roll (deg)"),
         ("height", "height (m)"), ("lateral", "lateral (m)")]


def main(result_path, out):
    with open(result_path) as f:
        result = json.load(f)
    frames = [fr for fr in result["frames"] if fr.get("status") == "ok"]
    os.makedirs(out, exist_ok=True)
    index = list(range(len(frames)))
    fig, axes = plt.subplots(len(NAMES), 1, figsize=(9, 11), sharex=True)
    mount = result.get("mount")
    for ax, (key, label) in zip(axes, NAMES):
        values = [fr["pose"][key] for fr in frames]
        ax.plot(index, values, ".-", lw=0.8, ms=3, color="tab:blue", label="per frame")
        sigmas = [fr.get("sigma", {}).get(key) for fr in frames]
        if all(s is not None for s in sigmas) and sigmas:
            ax.fill_between(index, [v - s for v, s in zip(values, sigmas)],
                            [v + s for v, s in zip(values, sigmas)], color="tab:blue",
                            alpha=0.25, lw=0, label="1 sigma")
        # The limits are the frames' (with their bands) and the mount's value: a mount sigma
        # wider than the frames' spread (the body-motion prior's, over few frames) is drawn as
        # dashed lines where it falls inside them, not allowed to flatten the frames.
        low = min([v - (s or 0.0) for v, s in zip(values, sigmas)] or [0.0])
        high = max([v + (s or 0.0) for v, s in zip(values, sigmas)] or [0.0])
        if mount and key in mount and key not in mount.get("unobservable", []):
            m = mount[key]
            low, high = min(low, m), max(high, m)
            ax.axhline(m, color="tab:red", lw=1.0, label="mount")
            s = mount.get("sigma", {}).get(key)
            if s is not None:
                for edge in (m - s, m + s):
                    ax.axhline(edge, color="tab:red", lw=0.8, ls="--")
        pad = 0.08 * (high - low) if high > low else max(abs(high), 1.0) * 1e-3
        ax.set_ylim(low - pad, high + pad)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    # The legend where the mount is drawn (pitch is never held).
    axes[1 if mount else 0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("frame (in order, solved frames only)")
    fig.suptitle("%s: %d frames solved" % (result.get("method", "result"), len(frames)))
    fig.tight_layout()
    fig.savefig(os.path.join(out, "pose.png"), dpi=90)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 3.5))
    rms = [fr["rms_px"] for fr in frames if "rms_px" in fr]
    if rms:
        ax.hist(rms, bins=min(40, max(5, len(rms) // 3)), color="tab:blue")
    ax.set_xlabel("residual RMS per frame (px)")
    ax.set_ylabel("frames")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "residuals.png"), dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.stderr.write(__doc__ + "\n")
        sys.exit(2)
    main(sys.argv[1], sys.argv[2])
