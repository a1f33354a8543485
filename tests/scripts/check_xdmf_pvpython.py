#!/usr/bin/env pvpython
# SPDX-License-Identifier: BSD-3-Clause
"""Open an amalgam master .xmf with ParaView's XDMF readers and check what they see.

Run with pvpython (ParaView's python). Checks, for "XDMF Reader" (XDMFReader) and, when
this ParaView has it, Xdmf3ReaderT: the time steps, the number of points at every time
step, the point-array names, the position range in z (0 in 2D), and optionally that
`rho` equals rho_base + time-step index and `id` spans a given range.
Exit 0: all good; 1: a check failed; 77: ParaView's python modules are missing (skip).
"""
import argparse
import sys

try:
    import paraview.simple as pvs
except ImportError as e:  # not ParaView's python
    print("paraview.simple not importable (%s): skipping" % e)
    sys.exit(77)

failures = []


def check(cond, msg):
    if not cond:
        failures.append(msg)
        print("FAIL: " + msg)


def open_reader(kind, path):
    ctor = getattr(pvs, kind)
    # The legacy reader names its file property FileNames, the Xdmf3 readers FileName.
    for prop in ("FileNames", "FileName"):
        try:
            return ctor(**{prop: [path]})
        except (AttributeError, TypeError, ValueError):
            continue
    raise RuntimeError("cannot construct %s for %s" % (kind, path))


def close(a, b, tol=1e-12):
    return abs(a - b) <= tol * max(1.0, abs(a), abs(b))


def check_reader(kind, args):
    print("-- %s on %s" % (kind, args.xmf))
    r = open_reader(kind, args.xmf)
    r.UpdatePipelineInformation()
    times = list(r.TimestepValues) if r.TimestepValues is not None else []
    if not isinstance(times, list):
        times = [times]
    print("   time steps: %s" % times)
    check(len(times) == len(args.times), "%s: %d time steps, expected %d" % (kind, len(times), len(args.times)))
    for t, want in zip(times, args.times):
        check(close(t, want), "%s: time %r, expected %r" % (kind, t, want))
    for k, t in enumerate(args.times):
        r.UpdatePipeline(t)
        info = r.GetDataInformation()
        npts = info.GetNumberOfPoints()
        check(npts == args.points, "%s: t=%g has %d points, expected %d" % (kind, t, npts, args.points))
        names = sorted(r.PointData.keys())
        if k == 0:
            print("   point arrays: %s" % names)
        missing = sorted(set(args.arrays) - set(names))
        check(not missing, "%s: t=%g lacks point arrays %s (has %s)" % (kind, t, missing, names))
        bounds = info.GetBounds()
        if args.dim == 2:
            check(bounds[4] == 0.0 and bounds[5] == 0.0, "%s: 2D z bounds %s, expected 0" % (kind, bounds[4:6]))
        if args.rho_base is not None and "rho" in names:
            lo, hi = r.PointData["rho"].GetRange()
            want = args.rho_base + k
            check(close(lo, want) and close(hi, want),
                  "%s: t=%g rho range (%g, %g), expected %g" % (kind, t, lo, hi, want))
        if args.id_range is not None and "id" in names:
            lo, hi = r.PointData["id"].GetRange()
            check((lo, hi) == tuple(args.id_range), "%s: id range (%g, %g), expected %s" % (kind, lo, hi, args.id_range))
        for name in args.arrays:
            if name not in names:
                continue
            ncomp = r.PointData[name].GetNumberOfComponents()
            want = 3 if name in ("v", "a") else 1
            check(ncomp == want, "%s: array %s has %d components, expected %d" % (kind, name, ncomp, want))
    pvs.Delete(r)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("xmf")
    ap.add_argument("--points", type=int, required=True)
    ap.add_argument("--times", type=lambda s: [float(x) for x in s.split(",")], required=True)
    ap.add_argument("--arrays", type=lambda s: s.split(","), required=True)
    ap.add_argument("--dim", type=int, default=3)
    ap.add_argument("--rho-base", type=float, default=None)
    ap.add_argument("--id-range", type=lambda s: [float(x) for x in s.split(",")], default=None)
    args = ap.parse_args()

    check_reader("XDMFReader", args)
    if hasattr(pvs, "Xdmf3ReaderT"):
        check_reader("Xdmf3ReaderT", args)
    else:
        print("note: this ParaView has no Xdmf3ReaderT; checked the legacy XDMF Reader only")

    if failures:
        print("%d check(s) failed" % len(failures))
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
