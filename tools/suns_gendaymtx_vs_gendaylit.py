#!/usr/bin/env python3
"""Each hour's sun from gendaymtx's -D file against gendaylit's, over a WEA file.

The annual methods take their suns from one `gendaymtx -d -D` run; the check hours' truth
from gendaylit. This prints how far the two are apart: hours where only one has a sun, the
largest direction difference, and the radiance ratios (every STEP-th hour with direct light).

    python3 tools/suns_gendaymtx_vs_gendaylit.py RADIANCE_BIN WEA [STEP]

RADIANCE_BIN: the engine's bin directory (`cfsrad engine path`'s bin).
"""
import math
import re
import subprocess
import sys
import tempfile

BEFORE = [0, 31, 59, 90, 120, 151, 181, 212, 243, 273, 304, 334]
NUM = r"(\S+)"


def header(lines):
    h = {}
    for l in lines[:6]:
        k, _, v = l.partition(" ")
        h[k] = v.strip()
    return h


def gendaymtx_suns(bin_, wea):
    with tempfile.TemporaryDirectory() as d:
        f = f"{d}/suns.rad"
        subprocess.run([f"{bin_}/gendaymtx", "-h", "-of", "-O0", "-m", "1", "-d", "-D", f, wea],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        text = open(f).read()
    pat = rf"void light solar(\d+)\s+0\s+0\s+3 {NUM} {NUM} {NUM}\s+solar\d+ source sun\d+\s+0\s+0\s+4 {NUM} {NUM} {NUM}"
    out = {}
    for m in re.finditer(pat, text):
        rad = 0.265 * float(m[2]) + 0.670 * float(m[3]) + 0.065 * float(m[4])
        d = [float(m[i]) for i in (5, 6, 7)]
        if rad > 0 and d[2] > 0:
            out[int(m[1])] = (rad, d)
    return out


def gendaylit_sun(bin_, h, mo, d, t, dn, dh):
    args = [f"{bin_}/gendaylit", str(mo), str(d), "%.4f" % t, "-a", h["latitude"], "-o", h["longitude"],
            "-m", h["time_zone"], "-W", str(dn), str(dh), "-O", "0"]
    text = subprocess.run(args, capture_output=True, text=True).stdout
    m = re.search(rf"void light solar\s+0\s+0\s+3 {NUM} {NUM} {NUM}\s+solar source sun\s+0\s+0\s+4 {NUM} {NUM} {NUM}", text)
    if not m:
        return None
    rad = 0.265 * float(m[1]) + 0.670 * float(m[2]) + 0.065 * float(m[3])
    d = [float(m[i]) for i in (4, 5, 6)]
    return (rad, d) if rad > 0 and d[2] > 0 else None


def main():
    bin_, wea = sys.argv[1], sys.argv[2]
    step = int(sys.argv[3]) if len(sys.argv) > 3 else 7
    lines = open(wea).read().splitlines()
    h = header(lines)
    mtx = gendaymtx_suns(bin_, wea)
    rows = [l.split() for l in lines[6:] if l.strip()]
    n = only_mtx = only_lit = 0
    worst_dir, ratios, sum_a, sum_b = 0.0, [], 0.0, 0.0
    for r in [r for r in rows if float(r[3]) > 0][::step]:
        mo, d, t, dn, dh = int(r[0]), int(r[1]), float(r[2]), float(r[3]), float(r[4])
        a = mtx.get((BEFORE[mo - 1] + d - 1) * 1440 + round(t * 60))
        b = gendaylit_sun(bin_, h, mo, d, t, dn, dh)
        n += 1
        if a and not b:
            only_mtx += 1
        elif b and not a:
            only_lit += 1
        elif a and b:
            worst_dir = max(worst_dir, max(abs(x - y) for x, y in zip(a[1], b[1])))
            ratios.append((abs(a[0] / b[0] - 1), mo, d, t, math.degrees(math.asin(b[1][2])), dn))
            sum_a, sum_b = sum_a + a[0], sum_b + b[0]
    ratios.sort(reverse=True)
    print(f"hours compared {n}: a sun in gendaymtx only {only_mtx}, in gendaylit only {only_lit}")
    print(f"largest direction component difference {worst_dir:.1e}")
    within = sum(1 for r in ratios if r[0] <= 0.001)
    print(f"radiance within 0.1 %: {within} of {len(ratios)}; largest differences:")
    for e, mo, d, t, alt, dn in ratios[:5]:
        print(f"  {mo}/{d} {t:.1f}h altitude {alt:.1f}°, direct normal {dn:g} W/m²: {100 * e:.2f} %")
    print(f"the suns' radiance summed over these hours: gendaymtx / gendaylit = {sum_a / sum_b:.5f}")


if __name__ == "__main__":
    main()
