#!/usr/bin/env python3
"""Shape of each jelly of the jelly-drop deck (inputs/12_jelly_drop_3d) over time.

Usage: jelly_analysis.py OUTPUT_DIR [--every K]

Reads OUTPUT_DIR/particles_*.h5 (needs fields material, kind, v, eps_p; the deck writes them) and
prints, per output and per solid material: the lowest and highest particle (y, gravity -y), the
width along x, the mean vertical velocity, the largest plastic strain and the share of particles
that ever yielded (eps_p > 0). At the end it compares each jelly with its first output: height
and width ratios (an elastic jelly comes back to about 1 and 1; a plastic one is lower and wider).
"""
import argparse
import glob
import os
import sys

import h5py
import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--every", type=int, default=1, help="print every K-th output (first and last always)")
    args = ap.parse_args()
    files = sorted(glob.glob(os.path.join(args.out, "particles_[0-9]*.h5")))
    if not files:
        sys.exit("no particles_*.h5 in " + args.out)
    first = {}
    last = {}
    print("#   t[s]  mat  y_min    y_max    width_x  vy_mean  eps_p_max  yielded")
    for k, f in enumerate(files):
        show = k % args.every == 0 or k == len(files) - 1
        with h5py.File(f, "r") as h:
            t = float(h.attrs["time"])
            kind = h["kind"][:]
            solid = kind >= 2
            x = h["x"][:][solid].astype(float)
            v = h["v"][:][solid].astype(float)
            mat = h["material"][:][solid]
            eps = h["eps_p"][:][solid].astype(float) if "eps_p" in h else np.zeros(len(x))
        for m in np.unique(mat):
            s = mat == m
            y0, y1 = x[s, 1].min(), x[s, 1].max()
            w = x[s, 0].max() - x[s, 0].min()
            row = (y0, y1, w)
            if m not in first:
                first[m] = row
            last[m] = row
            if not np.all(np.isfinite(x[s])):
                print(f"{t:8.3f} {m:4d}  non-finite positions")
                continue
            if show:
                print(f"{t:8.3f} {m:4d} {y0:8.4f} {y1:8.4f} {w:8.4f} {v[s, 1].mean():8.4f} "
                      f"{eps[s].max():9.3e} {np.mean(eps[s] > 0):7.3f}")
    for m in sorted(first):
        h0 = first[m][1] - first[m][0]
        h1 = last[m][1] - last[m][0]
        print(f"# material {m}: height {h1:.4f} m = {h1 / h0:.3f} of the first, width {last[m][2]:.4f} m = "
              f"{last[m][2] / first[m][2]:.3f} of the first, resting on y = {last[m][0]:.4f}")


if __name__ == "__main__":
    main()
