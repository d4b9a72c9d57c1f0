#!/usr/bin/env python3
"""Reference statistics of an OpenFAST text output, computed by third-party code only, for
crates/fwt-sim/tests/stats_reference.rs (test-only: never used by the simulator).

    python3 stats_reference.py RUN.out[.gz] EXPONENTS.csv > reference.csv

EXPONENTS.csv: `channel,m` rows (the Wöhler exponent of each channel, an input). Output columns:
channel, mean, std, min, max (pCrunch: its OpenFAST ASCII reader and AeroelasticOutput
statistics), del_rainflow ((sum n S^m / T)^(1/m) over the cycles of the `rainflow` package,
ASTM E1049 with half cycles 0.5, T = pCrunch's elapsed time), del_pcrunch (pCrunch's own
FatigueParams.compute_del: fatpack classifies the signal into 256 levels, counts the residue
by the repeated-residue method instead of as half cycles, and bins the ranges into 100 bins).

Needs: python3 -m pip install pcrunch==2.1.5 rainflow==3.3.0
"""
import csv
import gzip
import os
import shutil
import sys
import tempfile

import numpy as np
import rainflow
from pCrunch import FatigueParams, OpenFASTAscii


def main():
    path, exponents = sys.argv[1], sys.argv[2]
    m_of = {}
    with open(exponents, newline="") as f:
        for row in csv.DictReader(f):
            m_of[row["channel"]] = float(row["m"])
    tmp = None
    if path.endswith(".gz"):
        fd, tmp = tempfile.mkstemp(suffix=".out")
        with os.fdopen(fd, "wb") as out, gzip.open(path, "rb") as src:
            shutil.copyfileobj(src, out)
        path = tmp
    try:
        run = OpenFASTAscii(path)
    finally:
        if tmp:
            os.remove(tmp)
    stats = run.summary_stats()
    elapsed = float(run.elapsed_time)
    w = csv.writer(sys.stdout, lineterminator="\n")
    w.writerow(["channel", "mean", "std", "min", "max", "del_rainflow", "del_pcrunch"])
    for k, name in enumerate(run.channels):
        if name == "Time" or name not in m_of:
            continue
        m = m_of[name]
        y = np.asarray(run.data[:, k], dtype=float)
        s = stats[name]
        cycles = rainflow.count_cycles(y)
        total = sum(count * rng ** m for rng, count in cycles)
        del_rf = (total / elapsed) ** (1.0 / m)
        if np.ptp(y) > 0:
            del_pc = float(FatigueParams(slope=m).compute_del(y, elapsed))
        else:
            del_pc = 0.0
        w.writerow([name, repr(float(s["mean"])), repr(float(s["std"])), repr(float(s["min"])),
                    repr(float(s["max"])), repr(float(del_rf)), repr(del_pc)])


if __name__ == "__main__":
    main()
