"""What a call from Python costs against the command line doing the same work, measured in one
run (docs/python.md):

    python examples/python/overhead.py [path/to/cfsrad] [--annual]   # default: target/release/cfsrad

For each task: the median wall time of the Python call and of the CLI (a process start
included: that is what a script that shells out pays), and their ratio. --annual adds
`Model.annual` against `cfsrad annual --model` on a box room and two days of weather
(--quick, one sunny check hour; 3 runs each, alternating, as it takes a minute or so).
"""

import math
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import cfsrad

args = [a for a in sys.argv[1:] if a != "--annual"]
cli = args[0] if args else str(pathlib.Path(__file__).resolve().parents[2] / "target/release/cfsrad")
REPEAT = 7


def median_time(f, repeat=REPEAT):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def run(*args):
    subprocess.run([cli, *map(str, args)], check=True, capture_output=True)


with tempfile.TemporaryDirectory() as d:
    d = pathlib.Path(d)
    files = cfsrad.synth("lumitop", d / "set")
    xml = d / "l.xml"
    tasks = {
        "convert 145 files -> 145 x 1297 XML": (
            lambda: cfsrad.convert(files).save(d / "py.xml"),
            lambda: run("convert", "-q", "-o", d / "cli.xml", *files),
        ),
        "check --json of that XML": (
            lambda: cfsrad.Bsdf.load(xml).check(),
            lambda: run("check", "--json", xml),
        ),
        "rebin to Klems Full": (
            lambda: cfsrad.Bsdf.load(xml).rebin("kf").save(d / "py_kf.xml"),
            lambda: run("rebin", xml, "-o", d / "cli_kf.xml", "--basis", "kf"),
        ),
    }
    cfsrad.convert(files).save(xml)
    print(f"{'task':40s} {'python (s)':>11s} {'CLI (s)':>9s} {'ratio':>7s}")
    for name, (py, sh) in tasks.items():
        py()
        sh()  # warm both (page cache, engine found)
        tp, tc = median_time(py), median_time(sh)
        print(f"{name:40s} {tp:11.4f} {tc:9.4f} {tp / tc:7.3f}")


def box_room(d, files):
    """A 4 x 5 x 3 m room, a CFS window (1..3 x 1..2 m) in its south wall, a 1 m floor grid."""
    def poly(name, pts):
        return f"white polygon {name}\n0\n0\n{3 * len(pts)} " + " ".join(f"{x} {y} {z}" for x, y, z in pts) + "\n"
    (d / "materials.rad").write_text("void plastic white\n0\n0\n5 .6 .6 .6 0 0\n")
    (d / "room.rad").write_text("".join([
        poly("floor", [(0, 0, 0), (4, 0, 0), (4, 5, 0), (0, 5, 0)]),
        poly("ceiling", [(0, 0, 3), (0, 5, 3), (4, 5, 3), (4, 0, 3)]),
        poly("north", [(0, 5, 0), (4, 5, 0), (4, 5, 3), (0, 5, 3)]),
        poly("west", [(0, 0, 0), (0, 5, 0), (0, 5, 3), (0, 0, 3)]),
        poly("east", [(4, 0, 0), (4, 0, 3), (4, 5, 3), (4, 5, 0)]),
        poly("south", [(0, 0, 0), (0, 0, 3), (4, 0, 3), (4, 0, 0), (1, 0, 1), (3, 0, 1), (3, 0, 2), (1, 0, 2), (1, 0, 1), (4, 0, 0)]),
    ]))
    (d / "win.rad").write_text("void polygon win\n0\n0\n12 1 0.001 1  3 0.001 1  3 0.001 2  1 0.001 2\n")
    (d / "floor.rad").write_text("void polygon f\n0\n0\n12 0 0 0 4 0 0 4 5 0 0 5 0\n")
    cfsrad.convert(files, basis="klems-full").save(d / "cfs.xml")
    (d / "cfsrad.toml").write_text(
        '[model]\nname = "box"\nunits = "m"\nmaterials = ["materials.rad"]\nscene = ["room.rad"]\n\n'
        '[[window]]\nname = "south"\nfile = "win.rad"\nbsdf = "cfs.xml"\n\n'
        '[[grid]]\nname = "floor"\nsurface = "floor.rad"\nheight = 0.8\nspacing = 1.0\n')
    lines = ["place Lausanne", "latitude 46.52", "longitude -6.57", "time_zone -15", "site_elevation 400", "weather_data_file_units 1"]
    for day in (21, 22):
        for h in range(24):
            s = max(0.0, math.sin(math.pi * (h + 0.5 - 6) / 12))
            dn, dh = (750 * s ** 0.5, 90 * s) if day == 21 else (0, 220 * s)
            lines.append(f"3 {day} {h + 0.5} {dn:.0f} {dh:.0f}")
    (d / "two.wea").write_text("\n".join(lines) + "\n")
    return d / "cfsrad.toml", d / "two.wea"


if "--annual" in sys.argv:
    with tempfile.TemporaryDirectory() as d:
        d = pathlib.Path(d)
        toml, wea = box_room(d, cfsrad.synth("redirect", d / "set"))
        model = cfsrad.Model.load(toml)
        tp, tc = [], []
        for _ in range(3):  # alternating, so that both see the same load
            t = time.perf_counter()
            model.annual(wea, quick=True, out=d / "py", sunny_checks=1, overcast_checks=0)
            tp.append(time.perf_counter() - t)
            t = time.perf_counter()
            run("annual", "--model", toml, "--weather", wea, "--quick", "--sunny-checks", "1", "--overcast-checks", "0", "--out", d / "cli")
            tc.append(time.perf_counter() - t)
        tp, tc = statistics.median(tp), statistics.median(tc)
        print(f"{'annual, box room, 48 h, --quick (3 runs)':40s} {tp:11.4f} {tc:9.4f} {tp / tc:7.3f}")
