#!/usr/bin/env python3
"""Independent reference for the catenary mooring of the ITI barge, computed with MoorPy.

Test-only tool (never used by the simulator). Reads the MAP++ file with its own small parser,
expands `repeat` as MAP++ does (node positions rotated by -angle about z), and writes
`moorpy_itibarge.csv` beside this script with, at surge offsets 0, +-10, +-30 m:

* `HF`, `VF`, `T` per line (i = 1..8): MoorPy's catenary solver (`moorpy.Catenary.catenary`, the
  FAST v7 formulation re-implemented in Python) called directly in each line's plane with the
  MAP++ friction coefficient CB = 1.0;
* `F` (i = 1..6) and `K` (i, j = 1..6): loads on the platform about its reference point and the
  analytic 6x6 stiffness (`Body.getStiffnessA(lines_only=True)`) of a MoorPy `System`. MoorPy 1.3's
  `Line.staticSolve` replaces the friction coefficient of a line whose anchor is on the seabed by 0
  (`self.cb = -depthA - self.rA[2]`), so these two kinds are for CB = 0.

Usage: pip install moorpy==1.3.0; python3 moorpy_reference.py MAP_FILE
(run from crates/fwt-hydro/tests/data with MAP_FILE = ../../../../../shared/reference/openfast/deck/NRELOffshrBsline5MW_ITIBarge4_MAP.dat, the deck file, which is not copied into the repository).
"""
import importlib.metadata
import math
import os
import sys

import moorpy
import numpy as np
from moorpy.Catenary import catenary

DEPTH, RHO, G = 150.0, 1025.0, 9.80665
OFFSETS = [0.0, 10.0, -10.0, 30.0, -30.0]


def read_map(path):
    sections, cur = {}, None
    for raw in open(path):
        s = raw.strip()
        if s.startswith("---"):
            cur = s.strip("- ").split("-")[0].strip().upper()
            sections[cur] = []
        elif s and cur is not None:
            sections[cur].append(s.split())
    dict_rows = sections["LINE DICTIONARY"][2:]
    node_rows = sections["NODE PROPERTIES"][2:]
    line_rows = sections["LINE PROPERTIES"][2:]
    opt_rows = sections["SOLVER OPTIONS"][2:]
    types = {r[0]: dict(d=float(r[1]), m=float(r[2]), EA=float(r[3]), CB=float(r[4])) for r in dict_rows}
    nodes = []
    for r in node_rows:
        z = -DEPTH if r[4].lower() == "depth" else float(r[4])
        nodes.append((r[1].lower(), float(r[2]), float(r[3]), z))
    lines = [(r[1], float(r[2]), int(r[3]) - 1, int(r[4]) - 1) for r in line_rows]
    angles = [0.0]
    for r in opt_rows:
        if r[0].lower() == "repeat":
            angles += [float(a) for a in r[1:]]
    out = []
    for a in angles:
        c, s = math.cos(math.radians(a)), math.sin(math.radians(a))
        rot = lambda p: np.array([p[1] * c + p[2] * s, -p[1] * s + p[2] * c, p[3]])
        for t, length, ia, ib in lines:
            out.append(dict(type=types[t], L=length, anchor=rot(nodes[ia]), fair=rot(nodes[ib])))
    return out


def main():
    map_file = sys.argv[1]
    lines = read_map(map_file)
    here = os.path.dirname(os.path.abspath(__file__))
    rows = []

    # MoorPy System: one coupled body at the reference point, fixed anchors, fairleads on the body
    ms = moorpy.System(depth=DEPTH, rho=RHO, g=G)
    body = ms.addBody(-1, np.zeros(6))
    for k, ln in enumerate(lines):
        t = ln["type"]
        name = f"type{k}"
        # the dict form: MoorPy 1.3 computes w = (m - rho pi d_vol^2 / 4) g from it
        ms.setLineType(name=name, lineType=dict(m=t["m"], d_vol=t["d"], EA=t["EA"]))
        pa = ms.addPoint(1, ln["anchor"])
        pb = ms.addPoint(1, ln["fair"])
        body.attachPoint(len(ms.pointList), ln["fair"])
        ms.pointList[-1].type = 1
        ms.addLine(ln["L"], name, pointA=len(ms.pointList) - 1, pointB=len(ms.pointList))
    ms.initialize()

    for surge in OFFSETS:
        r6 = np.array([surge, 0, 0, 0, 0, 0.0])
        body.setPosition(r6)
        ms.solveEquilibrium()
        f = body.getForces(lines_only=True)
        K = body.getStiffnessA(lines_only=True)
        for i in range(6):
            rows.append((surge, "F", i + 1, 0, f[i]))
            for j in range(6):
                rows.append((surge, "K", i + 1, j + 1, K[i, j]))
        # per line, MAP++'s friction coefficient, MoorPy's catenary solver in the line plane
        for k, ln in enumerate(lines):
            t = ln["type"]
            w = (t["m"] - RHO * math.pi * t["d"] ** 2 / 4) * G
            fair = ln["fair"] + r6[:3]
            d = fair - ln["anchor"]
            xf, zf = math.hypot(d[0], d[1]), d[2]
            fah, fav, fbh, fbv, info = catenary(xf, zf, ln["L"], t["EA"], w, CB=t["CB"], Tol=1e-10, MaxIter=200)
            hf, vf = info["HF"], info["VF"]
            rows.append((surge, "HF", k + 1, 0, hf))
            rows.append((surge, "VF", k + 1, 0, vf))
            rows.append((surge, "T", k + 1, 0, math.hypot(hf, vf)))

    out = os.path.join(here, "moorpy_itibarge.csv")
    with open(out, "w") as fh:
        fh.write(f"# MoorPy {importlib.metadata.version('moorpy')} reference for the ITI-barge catenary mooring\n")
        fh.write(f"# command: python3 moorpy_reference.py {os.path.basename(map_file)} (numpy {np.__version__})\n")
        fh.write(f"# depth {DEPTH} m, rho {RHO} kg/m^3, g {G} m/s^2; HF/VF/T: moorpy.Catenary.catenary with the file's CB;\n")
        fh.write("# F, K: System with Body.getStiffnessA(lines_only=True), loads about the reference point, CB = 0 (MoorPy override)\n")
        fh.write("surge_m,kind,i,j,value\n")
        for r in rows:
            fh.write(f"{r[0]:.1f},{r[1]},{r[2]},{r[3]},{r[4]:.10e}\n")
    print(f"wrote {out} ({len(rows)} rows)")


if __name__ == "__main__":
    main()
