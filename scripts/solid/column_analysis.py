#!/usr/bin/env python3
"""Runout and final height of an axisymmetric sand column collapse from amalgam output.

Usage: column_analysis.py OUTPUT_DIR [--r0 0.1] [--h0 0.09] [--dx 0.005] [--ends]

Reads OUTPUT_DIR/particles_*.h5 (needs fields v, kind, id; eps_p if written), takes the sand
(kind 2) and prints, per output: time, kinetic energy / initial potential energy, the front
radius r_front (the largest horizontal distance from the column axis of a particle joined by a
path of neighbours closer than 1.5 dx to the deposit's centre), the 99th percentile
radius, the centre height (highest particle within r0/4 of the axis, + dx/2), the normalised
runout (r_front - r0)/r0, where written the share of the sand flagged `yielded` and the median
plastic strain of the top of the core (r < r0/4, y > 2 h0/3: the sand that must stay
undisturbed for a < 1.7), and, at the end, Lube et al. (2004)'s value: 1.24 a for a < 1.7,
1.6 a^(1/2) above (a = h0/r0). The column axis is the y axis through x = z = 0; gravity -y.

At the end it also follows the core's own particles (those that started within r0/4 of the
axis, matched by id between the first and the last output) by the height they started at:
the median vertical and radial displacement of each band, and the undisturbed height, the
largest start height below which every band moved less than 0.02 h0 down and 1 dx out
(Lube's undisturbed top for a < 1.7 means that height is h0). h_centre alone cannot tell a
core that sank from one whose top layers slid off.
"""
import argparse
import glob
import os
import sys

import h5py
import numpy as np


def lube(a):
    return 1.24 * a if a < 1.7 else 1.6 * np.sqrt(a)


def front_radius(x, dx):
    """The deposit's edge: the largest horizontal radius of the particles connected (closer
    than 1.5 dx, transitively) to the particle nearest the axis at the bottom; grains that slid
    off on their own (e.g. to the floor's rim) are not part of the deposit."""
    from collections import deque
    link = 1.5 * dx
    cell = np.floor(x / link).astype(np.int64)
    # particles sorted by cell: the members of a cell are one slice of `order`
    lo = cell.min(axis=0)
    c = cell - lo
    dims = c.max(axis=0) + 3
    key = (c[:, 0] + 1) + dims[0] * ((c[:, 1] + 1) + dims[1] * (c[:, 2] + 1))
    order = np.argsort(key, kind="stable")
    skey = key[order]
    offs = np.array([ox + dims[0] * (oy + dims[1] * oz) for ox in (-1, 0, 1) for oy in (-1, 0, 1)
                     for oz in (-1, 0, 1)], dtype=np.int64)
    r = np.hypot(x[:, 0], x[:, 2])
    start = int(np.argmin(r + np.abs(x[:, 1])))
    seen = np.zeros(len(x), bool)
    seen[start] = True
    q = deque([start])
    rf = 0.0
    while q:
        i = q.popleft()
        rf = max(rf, r[i])
        keys = key[i] + offs
        a = np.searchsorted(skey, keys, "left")
        b = np.searchsorted(skey, keys, "right")
        cand = np.concatenate([order[s:e] for s, e in zip(a, b) if e > s])
        cand = cand[~seen[cand]]
        if cand.size == 0:
            continue
        d2 = np.sum((x[cand] - x[i]) ** 2, axis=1)
        new = cand[d2 < link * link]
        seen[new] = True
        q.extend(new.tolist())
    return rf


def core_bands(x0, id0, x, ids, r0, h0, y_floor, dx, nbands=10):
    """The core's particles (r < r0/4 at the start) by start height: median displacements, and
    the undisturbed height (see the module's doc)."""
    order = np.argsort(id0)
    k = order[np.searchsorted(id0[order], ids)]
    start = x0[k]
    r_start = np.hypot(start[:, 0], start[:, 2])
    core = r_start < r0 / 4
    y0 = start[:, 1] - y_floor
    dy = x[:, 1] - start[:, 1]
    dr = np.hypot(x[:, 0], x[:, 2]) - r_start
    print(f"# core (started at r < r0/4) by start height: band/h0  n  median dy/h0  median dr/dx  share moved > 1 dx")
    undisturbed = 0.0
    intact = True
    for b in range(nbands):
        lo, hi = b * h0 / nbands, (b + 1) * h0 / nbands
        m = core & (y0 >= lo) & (y0 < hi)
        if not np.any(m):
            continue
        mdy, mdr = np.median(dy[m]), np.median(dr[m])
        moved = np.mean(np.hypot(dy[m], dr[m]) > dx)
        print(f"#   {lo / h0:4.2f}-{hi / h0:4.2f} {m.sum():6d} {mdy / h0:+8.3f} {mdr / dx:+8.2f} {moved:8.2f}")
        intact = intact and mdy > -0.02 * h0 and mdr < dx
        if intact:
            undisturbed = hi
    print(f"# core undisturbed up to a start height of {undisturbed / h0:.2f} h0 (every band below: "
          f"median drop < 0.02 h0, median outward move < 1 dx)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--r0", type=float, default=0.1)
    ap.add_argument("--h0", type=float, default=None, help="initial height (default: from the first output)")
    ap.add_argument("--dx", type=float, default=None, help="spacing (default: from the deck in the file)")
    ap.add_argument("--ends", action="store_true", help="only the first and the last output")
    args = ap.parse_args()
    files = sorted(glob.glob(os.path.join(args.out, "particles_[0-9]*.h5")))
    if not files:
        sys.exit("no particles_*.h5 in " + args.out)
    if args.ends:
        files = [files[0], files[-1]] if len(files) > 1 else files
    g = 9.81
    ep0 = None
    for k, f in enumerate(files):
        with h5py.File(f, "r") as h:
            t = float(h.attrs["time"])
            kind = h["kind"][:]
            x = h["x"][:][kind == 2].astype(float)
            v = h["v"][:][kind == 2].astype(float)
            yl = h["yielded"][:][kind == 2] if "yielded" in h else None
            ep = h["eps_p"][:][kind == 2].astype(float) if "eps_p" in h else None
            if args.dx is None:
                deck = h.attrs["deck"]
                deck = deck.decode() if isinstance(deck, bytes) else deck
                for line in deck.splitlines():
                    if line.strip().startswith("dx:"):
                        args.dx = float(line.split(":")[1])
                        break
        dx = args.dx
        if k == 0:
            h0 = args.h0 if args.h0 is not None else x[:, 1].max() + dx / 2
            ep0 = np.sum(g * x[:, 1])  # per unit particle mass
            y_floor = x[:, 1].min() - dx / 2
            n_layer = np.sum(np.abs(x[:, 1] - x[:, 1].min()) < 1e-9)
            planar = np.all(x[:, 2] == 0)  # a plane-strain deck: r is |x|, r0 the half-width
            r0 = n_layer * dx / 2 if planar else np.sqrt(n_layer * dx * dx / np.pi)  # the lattice column's radius
            print(f"# {len(x)} sand particles, dx = {dx}, h0 = {h0:.4f}, r0 (lattice) = {r0:.4f} "
                  f"(nominal {args.r0}), a = {h0 / r0:.3f}")
            print("#    t[s]   Ek/Ep0   r_front   r_99    h_centre  runout  yielded  core_eps_p")
        ids = h5py.File(f, "r")["id"][:][kind == 2]
        if k == 0:
            x_first, id_first = x.copy(), ids.copy()
        ek = 0.5 * np.sum(v * v)
        r = np.hypot(x[:, 0], x[:, 2])
        rf = front_radius(x, dx)
        r99 = np.percentile(r, 99)
        centre = r < r0 / 4
        hc = x[centre, 1].max() + dx / 2 if np.any(centre) else 0.0
        ys = f"{np.mean(yl > 0):8.2f}" if yl is not None else "       -"
        core_top = centre & (x[:, 1] - y_floor > 2 * h0 / 3)
        es = f"{np.median(ep[core_top]):11.3f}" if ep is not None and np.any(core_top) else "          -"
        print(f"{t:9.4f} {ek / ep0:8.2e} {rf:8.4f} {r99:8.4f} {hc:8.4f} {(rf - r0) / r0:7.3f} {ys} {es}")
    # the deposit's thickness against radius at the end: annuli dx wide, the highest sand
    # particle in each (+ dx/2, the floor's surface at y = min of the first output - dx/2)
    r = np.hypot(x[:, 0], x[:, 2])
    floor = y_floor
    nb = int(np.ceil(r.max() / dx)) + 1
    top = np.full(nb, -np.inf)
    np.maximum.at(top, (r / dx).astype(int), x[:, 1])
    thick = np.where(np.isfinite(top), top + dx / 2 - floor, 0.0)
    print("# final profile: r/r0 thickness/h0 (annuli of width dx)")
    for b in range(0, nb, max(1, nb // 40)):
        print(f"#   {(b + 0.5) * dx / r0:6.3f} {thick[b] / h0:6.3f}")
    for frac in (0.02, 0.05, 0.1):
        # the first annulus beyond the centre thinner than frac h0 ends the deposit
        thin = np.nonzero(thick < frac * h0)[0]
        inner = r[r < thin[0] * dx] if thin.size else r
        edge = inner.max() if inner.size else 0.0  # the outermost particle of the thick part
        print(f"# runout where the deposit first gets thinner than {frac:.2f} h0 ({frac * h0 / dx:.1f} dx): "
              f"{(edge - r0) / r0:.3f}")
    core_bands(x_first, id_first, x, ids, r0, h0, y_floor, dx)
    a = h0 / r0
    print(f"# final: runout (r_front - r0)/r0 = {(rf - r0) / r0:.3f}, Lube et al. 2004: {lube(a):.3f} "
          f"(a = {a:.3f}), error {((rf - r0) / r0 - lube(a)) / lube(a):+.1%}; h_centre/h0 = {hc / h0:.3f}")


if __name__ == "__main__":
    main()
