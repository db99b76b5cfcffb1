"""Benchmark of the stereo stage: time per image pair for correlation, and the
interpolation rate (points per second), on one core.

Runs on a campaign and its calibration produced by the workflow:

    snakemake -j2 --until stereo_calibrate generate_stereo_run   # or the whole study
    python bench/stereo_bench.py [--campaign results/campaign] [--section qc_track] [--pairs 4]

Prints a Markdown table for docs/performance.md.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import cv2
import numpy as np
import yaml

from roadtex.campaign.manifest import load_campaign
from roadtex.stereo.images import read_pairs_csv
from roadtex.stereo.interpolate import idw_grid
from roadtex.stereo.reconstruct import calibration_and_rectification, reconstruct_pair

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--campaign", default="results/campaign")
    ap.add_argument("--calibration", default="results/stereo/calibration.json")
    ap.add_argument("--section", default="qc_track")
    ap.add_argument("--pairs", type=int, default=4)
    args = ap.parse_args()
    cv2.setNumThreads(1)
    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())["stereo"]
    campaign = load_campaign(args.campaign, check_files=False)
    calib, rect = calibration_and_rectification(args.calibration, cfg["calibration"]["rectify_alpha"])
    pairs = read_pairs_csv(campaign.stereo_road(args.section).path)[: args.pairs]
    times, clouds = [], []
    for p in pairs:
        t0 = time.perf_counter()
        clouds.append(reconstruct_pair(p.pair_id, p.left, p.right, calib, rect, cfg["correlation"]))
        times.append(time.perf_counter() - t0)
    pts = np.vstack([c.points for c in clouds])
    # Interpolate in the camera frame of the first pair: a plane grid over the points' extent.
    step = cfg["interpolation"]["step_mm"] * 1e-3
    x = np.arange(pts[:, 0].min(), pts[:, 0].max(), step)
    y = np.arange(pts[:, 1].min(), pts[:, 1].max(), step)
    xyz = pts[:, [0, 1, 2]]
    t0 = time.perf_counter()
    z, _ = idw_grid(xyz, x, y, cfg["interpolation"]["radius_mm"] * 1e-3, cfg["interpolation"]["k"])
    t_idw = time.perf_counter() - t0
    n_img = cv2.imread(str(pairs[0].left), cv2.IMREAD_GRAYSCALE).shape
    print(f"| image size | {n_img[1]} x {n_img[0]} px |")
    print(f"| correlation + triangulation per pair (1 core) | {np.median(times):.2f} s (median of {len(times)}) |")
    print(f"| points per pair | {np.median([c.points.shape[0] for c in clouds]):.0f} |")
    print(f"| interpolation | {pts.shape[0] / t_idw:.3g} points/s, {z.size / t_idw:.3g} nodes/s "
          f"({pts.shape[0]} points onto {z.size} nodes in {t_idw:.2f} s) |")


if __name__ == "__main__":
    main()
