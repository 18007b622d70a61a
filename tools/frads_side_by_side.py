#!/usr/bin/env python3
"""frads' three-phase on a cfsrad model, beside `cfsrad annual` (docs/model.md, "Figures").

Runs frads (LBNL, PyPI `frads`, tried with 2.1.16) three-phase on the SAME model as a
finished `cfsrad annual --model M` run: the same geometry and materials, the same sensors
(read from the run's `sensors/<grid>.pts`, in its column order), the same weather (the
run's own WEA, `work/weather.wea`, the sky of each hour at its middle as cfsrad takes it),
each CFS window with a Klems Full version of its BSDF (`--klems WINDOW=FILE.xml`: frads and
dctimestep read Klems matrices only). Then its check-hour error against cfsrad's ray-traced
truth at the same check hours (`annual.json` `check_hours[].truth_lux`).

How the model is given to frads (findings.md §8):
- each window's polygons face INTO the room (frads' rfluxmtx returns 0 otherwise): the
  vertex order is reversed where the polygon's right-hand normal disagrees with the room
  normal cfsrad found (`annual.json` `windows[].room_normal`);
- windows are not in the scene (frads makes them receivers/senders); the CFS openings are
  holes in the user's scene files, the plain window's own file is left out of the scene;
- a plain window is a frads window too (three-phase has no other way in for daylight): a
  diagonal Klems Full BSDF whose transmittance per Klems band is the model's own glass
  material, measured by rtrace at each band's centre angle (`glass_klems.xml`);
- frads' defaults for every ray-tracing setting (sky r4, V `-ab 5 -ad 8192 -lw 5e-5`, D
  `-ab 2 -c 5000`), its own sky matrices (gendaymtx with the sun in patches), its own
  year (`calculate_sensor_from_wea`) and its own single hours (`calculate_sensor`) for the
  check hours; `num_processors` as given (default 2: this machine's cores).

Usage (in a venv holding frads; not part of CI):
  python3 tools/frads_side_by_side.py --model DIR/cfsrad.toml --annual OUT \
      --klems south=DIR/lumitop_klems.xml --klems roof=DIR/redirect_klems.xml --out FRADS
Writes FRADS/side_by_side.json (times, per check hour frads' RMS beside cfsrad's methods)
and FRADS/frads_year.csv (month,day,hour,s0,... for the hours frads computes).
"""

import argparse
import json
import math
import os
import re
import resource
import shutil
import subprocess
import sys
import time
import tomllib
from datetime import datetime
from pathlib import Path

# Klems Full: theta band limits (degrees) and patches per band.
KLEMS_THETA = [0, 5, 15, 25, 35, 45, 55, 65, 75, 90]
KLEMS_N = [1, 8, 16, 20, 24, 24, 24, 16, 12]


def cpu_seconds():
    s = resource.getrusage(resource.RUSAGE_SELF)
    c = resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


def parse_polygons(text):
    """(modifier, name, [[x,y,z],...]) of every polygon in a Radiance file."""
    toks = re.sub(r"#.*", "", text).split()
    out, i = [], 0
    while i + 2 < len(toks):
        mod, typ, name = toks[i : i + 3]
        i += 3
        args = []
        for _ in range(3):
            n = int(toks[i])
            args.append(toks[i + 1 : i + 1 + n])
            i += 1 + n
        if typ == "polygon":
            v = [float(x) for x in args[2]]
            out.append((mod, name, [v[k : k + 3] for k in range(0, len(v), 3)]))
    return out


def normal(pts):
    nx = ny = nz = 0.0
    for a, b in zip(pts, pts[1:] + pts[:1]):
        nx += (a[1] - b[1]) * (a[2] + b[2])
        ny += (a[2] - b[2]) * (a[0] + b[0])
        nz += (a[0] - b[0]) * (a[1] + b[1])
    return [nx, ny, nz]


def polygon_text(mod, name, pts):
    body = "\n".join(f"  {p[0]:g} {p[1]:g} {p[2]:g}" for p in pts)
    return f"{mod} polygon {name}\n0\n0\n{3 * len(pts)}\n{body}\n\n"


def room_facing(files, room_normal, mod="void"):
    """The window's polygons with their normals facing the room (frads' requirement)."""
    text = ""
    for f in files:
        for _m, name, pts in parse_polygons(Path(f).read_text()):
            n = normal(pts)
            if sum(a * b for a, b in zip(n, room_normal)) < 0:
                pts = pts[::-1]
            text += polygon_text(mod, name, pts)
    return text


def glass_transmittance(rtrace, oconv, materials, glass_mod, work, thetas):
    """rtrace through a 100 m pane of the model's glass toward a source of radiance 1 filling the
    hemisphere beyond it (the reflected ray, going back, sees none of it)."""
    scene = work / "glass_tau.rad"
    scene.write_text(
        f"{glass_mod} polygon pane\n0\n0\n12\n -50 -50 0\n 50 -50 0\n 50 50 0\n -50 50 0\n\n"
        "void glow one\n0\n0\n4 1 1 1 0\n\none source up\n0\n0\n4 0 0 1 180\n"
    )
    oct_ = work / "glass_tau.oct"
    with open(oct_, "wb") as f:
        subprocess.run([oconv, *materials, str(scene)], check=True, stdout=f)
    rays = "".join(f"0 0 -1 {math.sin(math.radians(t)):.9f} 0 {math.cos(math.radians(t)):.9f}\n" for t in thetas)
    r = subprocess.run([rtrace, "-h", "-ab", "0", "-lr", "8", "-lw", "1e-9", str(oct_)], input=rays.encode(), check=True, capture_output=True)
    return [float(line.split()[1]) for line in r.stdout.decode().splitlines() if line.strip()]


def glass_klems_xml(template_xml, taus, out):
    """A diagonal Klems Full BTDF (straight through) with transmittance taus[band]."""
    diag = []
    for b, n in enumerate(KLEMS_N):
        t0, t1 = math.radians(KLEMS_THETA[b]), math.radians(KLEMS_THETA[b + 1])
        omega = math.pi * (math.sin(t1) ** 2 - math.sin(t0) ** 2) / n
        diag += [taus[b] / omega] * n
    rows = []
    for i in range(145):
        rows.append(", ".join(f"{diag[i]:.6g}" if j == i else "0" for j in range(145)))
    text = Path(template_xml).read_text()
    text = re.sub(r"<ScatteringData>.*?</ScatteringData>", "<ScatteringData>\n" + ",\n".join(rows) + "\n</ScatteringData>", text, flags=re.S)
    Path(out).write_text(text)


def rms_rel(values, truth):
    num = sum((v - t) ** 2 for v, t in zip(values, truth)) / len(truth)
    den = sum(t * t for t in truth) / len(truth)
    return math.sqrt(num / den)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", required=True, help="the cfsrad.toml the annual run used")
    ap.add_argument("--annual", required=True, help="the cfsrad annual output directory")
    ap.add_argument("--klems", action="append", default=[], help="WINDOW=FILE.xml, a Klems Full BSDF for a CFS window")
    ap.add_argument("--out", required=True)
    ap.add_argument("--nproc", type=int, default=2)
    ap.add_argument("--try-settings", action="store_true", help="tiny ray-tracing settings to try the driver (not for figures)")
    a = ap.parse_args()

    import frads as fr
    import pyradiance as pr

    model_path = Path(a.model).resolve()
    mdir = model_path.parent
    toml = tomllib.loads(model_path.read_text())
    annual = Path(a.annual).resolve()
    aj = json.loads((annual / "annual.json").read_text())
    out = Path(a.out).resolve()
    if out.exists():
        shutil.rmtree(out)
    (out / "work").mkdir(parents=True)
    work = out / "work"
    klems = dict(k.split("=", 1) for k in a.klems)
    radbin = Path(pr.__file__).parent / "bin"
    info = {"frads": fr.__version__ if hasattr(fr, "__version__") else "", "pyradiance": pr.__version__ if hasattr(pr, "__version__") else "", "radiance_bin": str(radbin)}

    # Sensors: every grid of the annual run, in its order (truth_lux's order).
    sensors = []
    for g in aj["grids"]:
        for line in (annual / "sensors" / f"{g['name']}.pts").read_text().split("\n"):
            if line.strip():
                sensors.append([float(x) for x in line.split()])
    assert len(sensors) == aj["sensors"], (len(sensors), aj["sensors"])

    materials = [str(mdir / f) for f in toml["model"].get("materials", [])]
    scene = [str(mdir / f) for f in toml["model"].get("scene", [])]
    normals = {w["name"]: w["room_normal"] for w in aj["windows"]}
    windows, matrices = {}, {}
    for w in toml["window"]:
        files = w["file"] if isinstance(w["file"], list) else [w["file"]]
        files = [mdir / f for f in files]
        text = room_facing(files, normals[w["name"]])
        if "bsdf" in w:
            xml = Path(klems[w["name"]]).resolve()
        else:
            # Plain glazing: its own material's transmittance per Klems band, diagonal.
            mod = parse_polygons(files[0].read_text())[0][0]
            thetas = [0.0] + [0.5 * (KLEMS_THETA[b] + KLEMS_THETA[b + 1]) for b in range(1, 9)]
            taus = glass_transmittance(str(radbin / "rtrace"), str(radbin / "oconv"), materials, mod, work, thetas)
            info[f"{w['name']}_tau_by_band"] = dict(zip([f"{t:g}" for t in thetas], taus))
            xml = work / f"{w['name']}_glass_klems.xml"
            glass_klems_xml(klems_template(work, radbin), taus, xml)
        (work / f"{w['name']}.rad").write_text(text)
        windows[w["name"]] = {"file": str(work / f"{w['name']}.rad"), "matrix_name": w["name"]}
        matrices[w["name"]] = {"matrix_file": str(xml)}

    wea = annual / "work" / "weather.wea"
    cfg = {
        "settings": {"method": "3phase", "wea_file": str(wea), "num_processors": a.nproc, "output_directory": str(work / "frads"), "overwrite": True},
        "model": {
            "materials": {"files": [Path(m) for m in materials], "matrices": matrices},
            "scene": {"files": [Path(s) for s in scene]},
            "windows": windows,
            "sensors": {"all": {"data": sensors}},
        },
    }
    if a.try_settings:
        cfg["settings"].update({"sensor_window_matrix": ["-ab", "1", "-ad", "64"], "daylight_matrix": ["-ab", "1", "-c", "50"]})
    t0, c0 = time.time(), cpu_seconds()
    config = fr.WorkflowConfig.from_dict(cfg)
    wf = fr.ThreePhaseMethod(config)
    wf.generate_matrices()
    t1, c1 = time.time(), cpu_seconds()
    year = wf.calculate_sensor_from_wea("all")
    t2, c2 = time.time(), cpu_seconds()

    # The check hours: frads' own single-hour call at each hour's sky time and weather.
    rows = {}
    for li in wea.read_text().splitlines()[6:]:
        p = li.split()
        if len(p) >= 5:
            rows[(int(p[0]), int(p[1]), float(p[2]))] = (float(p[3]), float(p[4]))
    checks = []
    for c in aj["check_hours"]:
        m, d, h = c["month"], c["day"], c["hour"]
        key = (m, d, h - 0.5)
        dni, dhi = rows[key]
        when = datetime(datetime.today().year, m, d, h - 1, 30)
        bsdf = {n: n for n in windows}
        v = wf.calculate_sensor("all", bsdf, when, dni, dhi)
        vals = [float(x) for x in v.reshape(-1)]
        truth = c["truth_lux"]
        entry = {"month": m, "day": d, "hour": h, "sunny": c["sunny"], "dni": dni, "dhi": dhi, "truth_mean_lux": c["truth_mean_lux"],
                 "frads_mean_lux": sum(vals) / len(vals), "frads_rmse_rel": rms_rel(vals, truth), "cfsrad_methods_rmse_rel": c["rmse_rel"],
                 "frads_over_truth": [min(v / t for v, t in zip(vals, truth)), max(v / t for v, t in zip(vals, truth))],
                 "frads_lux": vals, "windows": per_window(fr, wf, when, dni, dhi, c)}
        checks.append(entry)
        print(f"{m}/{d} {h}h {'sun' if c['sunny'] else 'overcast'}: truth {c['truth_mean_lux']:.0f} lx, frads {entry['frads_mean_lux']:.0f} lx "
              f"RMS {100 * entry['frads_rmse_rel']:.1f} %; cfsrad {100 * c['rmse_rel']['cfsrad']:.1f} %, three-phase {100 * c['rmse_rel']['three-phase']:.1f} %")
    t3 = time.time()
    res = {
        "info": info,
        "sensors": len(sensors),
        "hours_computed": int(year.shape[1]),
        "frads_wall_s": {"matrices": t1 - t0, "year_timestep": t2 - t1, "year_total": t2 - t0, "check_hours": t3 - t2},
        "frads_cpu_s": {"matrices": c1 - c0, "year_timestep": c2 - c1, "year_total": c2 - c0},
        "cfsrad": {k: {"wall_s": v["wall_s"], "cpu_s": v["cpu_s"]} for k, v in aj["methods"].items()},
        "cfsrad_total": aj.get("total"),
        "check_hours": checks,
    }
    (out / "side_by_side.json").write_text(json.dumps(res, indent=1))
    np_year = year
    with open(out / "frads_year.csv", "w") as f:
        f.write("column," + ",".join(f"s{i}" for i in range(len(sensors))) + "\n")
        for j in range(np_year.shape[1]):
            f.write(f"{j}," + ",".join(f"{np_year[i, j]:.1f}" for i in range(np_year.shape[0])) + "\n")
    print(json.dumps({k: res[k] for k in ("sensors", "hours_computed", "frads_wall_s", "frads_cpu_s", "cfsrad", "cfsrad_total")}, indent=1))


def per_window(fr, wf, when, dni, dhi, check):
    """Each CFS window's part of frads' hour (calculate_sensor's own sum, term by term)
    against cfsrad's truth of that window alone (`check_hours[].windows`)."""
    from frads.matrix import matrix_multiply_rgb

    sky = wf.get_sky_matrix(when, dni, dhi)
    out = {}
    for idx, name in enumerate(wf.config.model.windows):
        if name not in check.get("windows", {}):
            continue
        v = matrix_multiply_rgb(wf.sensor_window_matrices["all"].array[idx], wf.window_bsdfs[name], wf.daylight_matrices[name].array, sky, weights=[47.4, 119.9, 11.6])
        vals = [float(x) for x in v.reshape(-1)]
        truth = check["windows"][name]["truth_lux"]
        out[name] = {"truth_mean_lux": check["windows"][name]["truth_mean_lux"], "frads_mean_lux": sum(vals) / len(vals), "frads_rmse_rel": rms_rel(vals, truth),
                     "cfsrad_methods_rmse_rel": check["windows"][name]["rmse_rel"]}
    return out


def klems_template(work, radbin):
    """A Klems Full BSDF XML skeleton (AngleBasis and one block) to hold the glass's matrix."""
    t = work / "klems_template.xml"
    if not t.exists():
        cfsrad = os.environ.get("CFSRAD", "cfsrad")
        subprocess.run([cfsrad, "convert", "--identity", "--basis", "klems-full", "-q", "-o", str(t)], check=True, capture_output=True)
    return t


if __name__ == "__main__":
    sys.exit(main())
