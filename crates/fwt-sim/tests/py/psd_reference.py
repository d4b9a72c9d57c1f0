#!/usr/bin/env python3
"""Welch PSD of a sampled signal by scipy.signal.welch with its defaults (Hann window, half
overlap, constant detrend, density scaling), for crates/fwt-sim/tests/stats_reference.rs.

    python3 psd_reference.py SIGNAL.txt DT NPERSEG > psd.csv     (SIGNAL.txt: one value per line)
"""
import sys

import numpy as np
from scipy.signal import welch

y = np.loadtxt(sys.argv[1])
f, p = welch(y, fs=1.0 / float(sys.argv[2]), nperseg=int(sys.argv[3]))
for a, b in zip(f, p):
    print(f"{float(a)!r},{float(b)!r}")
