"""What a call from Python costs against the command line doing the same work, measured in one
run (docs/python.md):

    python examples/python/overhead.py [path/to/cfsrad]   # default: target/release/cfsrad

For each task: the median wall time of the Python call and of the CLI (a process start
included: that is what a script that shells out pays), and their ratio.
"""

import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import cfsrad

cli = sys.argv[1] if len(sys.argv) > 1 else str(pathlib.Path(__file__).resolve().parents[2] / "target/release/cfsrad")
REPEAT = 7


def median_time(f):
    times = []
    for _ in range(REPEAT):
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
