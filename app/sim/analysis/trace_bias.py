#!/usr/bin/python3
"""Where the measurement and the followed track sit against the truth, from a KESTREL_SIM_TRACE file.

For the frames in [t0, t1] that have a measurement z(...) and a good track T<id>g(...), fits
    offset = a + b * (truth's image motion per frame)
for the first measurement and for the track against the truth tgt=(...) (camera normalized,
undistorted), in x and y. b near -1 means one frame of lag; a is the bias.

    KESTREL_SIM_TRACE=/tmp/tr.txt kestrel-sim --scenario app/sim/scenarios/square.yaml --seed 1 --out /tmp/o --no-video
    app/sim/analysis/trace_bias.py /tmp/tr.txt 13 20.5
"""
import re
import sys

import numpy as np


def main():
    path, t0, t1 = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    rows = []
    pat = re.compile(r'([\d.]+) .*tgt=\(([-\d.]+),([-\d.]+)\).* z\(([-\d.]+),([-\d.]+)\).*T(\d+)g\(([-\d.]+),([-\d.]+) ')
    for line in open(path):
        m = pat.match(line)
        if not m:
            continue
        t = float(m.group(1))
        if t0 <= t <= t1:
            rows.append([t] + [float(m.group(i)) for i in (2, 3, 4, 5, 7, 8)])
    if len(rows) < 3:
        sys.exit("fewer than 3 frames with a measurement and a good track in the window")
    a = np.array(rows)
    for name, c in (("measurement", 3), ("track", 5)):
        for axis, k in (("x", 0), ("y", 1)):
            d = np.gradient(a[:, 1 + k])
            off = a[:, c + k] - a[:, 1 + k]
            A = np.c_[np.ones(len(d)), d]
            co = np.linalg.lstsq(A, off, rcond=None)[0]
            print("%-11s %s: offset = %+.4f %+.2f * (truth motion per frame), residual sd %.4f, n %d"
                  % (name, axis, co[0], co[1], (off - A @ co).std(), len(a)))


if __name__ == "__main__":
    main()
