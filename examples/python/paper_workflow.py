"""The paper's workflow from Python: measured BTDF files -> BSDF matrix -> check -> a room as a
model -> one moment with a picture -> a (short) year.

    pip install ./python matplotlib
    python examples/python/paper_workflow.py            # writes into ./cfsrad-python-example/

The "measurements" are a synthetic Lumitop-like data set (`cfsrad.synth`), so the script runs
anywhere; point `files` at your own IEA 21 files instead.
"""

import pathlib
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import cfsrad

out = pathlib.Path("cfsrad-python-example").resolve()
out.mkdir(exist_ok=True)

# 1. Convert: one IEA 21 file per incidence -> a 145 x 1297 matrix (EPFL bases).
files = cfsrad.synth("lumitop", out / "measured")
bsdf = cfsrad.convert(files)
bsdf.save(out / "lumitop.xml")
print(bsdf)  # <cfsrad.Bsdf (converted): 145 x 1297 ...>

# 2. Check: transmittance per incidence, energy conservation, negative values.
report = bsdf.check()
tf = report["components"][0]
print(f"hemispherical transmittance: {tf['min_hemispherical']:.3f} .. {tf['max_hemispherical']:.3f}")
print("energy violations:", len(tf["energy_violations"]))

theta = bsdf.basis_in.angles[:, 0]
fig, ax = plt.subplots(1, 2, figsize=(11, 4))
ax[0].plot(theta, tf["hemispherical"], "o", ms=3)
ax[0].set(xlabel="incidence θ (°)", ylabel="hemispherical transmittance", title="τ per incidence")

# The matrix: column i = light arriving along incident patch i, rows = where it goes.
m = bsdf.matrix()  # shape (1297 outgoing, 145 incident)
i = bsdf.basis_in.patch_of([0.0, -np.sin(np.radians(25)), np.cos(np.radians(25))])  # a low sun, going down
d = bsdf.basis_out.directions
sc = ax[1].scatter(d[:, 0], d[:, 1], c=np.log10(m[:, i] + 1e-3), s=6, cmap="inferno")
ax[1].set(aspect="equal", title=f"where incidence {i} goes (log10 BTDF)", xlabel="x", ylabel="y (up)")
fig.colorbar(sc, ax=ax[1])
fig.tight_layout()
fig.savefig(out / "bsdf.png", dpi=120)


# 3. The room as a model (docs/model.md): a 4 x 5 x 3 m office, the CFS in the upper part
# of the façade (y = 0, facing south), a work plane at 0.8 m and a view from the back.
def quad(name, *v):
    return f"white polygon {name}\n0\n0\n12 " + "  ".join(" ".join(map(str, p)) for p in v) + "\n"


# Walls, floor and ceiling facing into the room; the façade has the opening x 0.5..3.5,
# z 1.9..2.8, which the CFS window fills (cfsrad's mkillum makes it a light source).
(out / "materials.rad").write_text("void plastic white\n0\n0\n5 .6 .6 .6 0 0\n")
(out / "room.rad").write_text("".join([
    quad("floor", (0, 0, 0), (4, 0, 0), (4, 5, 0), (0, 5, 0)),
    quad("ceiling", (0, 0, 3), (0, 5, 3), (4, 5, 3), (4, 0, 3)),
    quad("back", (0, 5, 0), (4, 5, 0), (4, 5, 3), (0, 5, 3)),
    quad("left", (0, 0, 0), (0, 5, 0), (0, 5, 3), (0, 0, 3)),
    quad("right", (4, 0, 0), (4, 0, 3), (4, 5, 3), (4, 5, 0)),
    quad("facade_low", (0, 0, 0), (0, 0, 1.9), (4, 0, 1.9), (4, 0, 0)),
    quad("facade_top", (0, 0, 2.8), (0, 0, 3), (4, 0, 3), (4, 0, 2.8)),
    quad("facade_l", (0, 0, 1.9), (0, 0, 2.8), (0.5, 0, 2.8), (0.5, 0, 1.9)),
    quad("facade_r", (3.5, 0, 1.9), (3.5, 0, 2.8), (4, 0, 2.8), (4, 0, 1.9)),
]))
(out / "upper.rad").write_text("void polygon upper\n0\n0\n12 0.5 0.001 1.9  0.5 0.001 2.8  3.5 0.001 2.8  3.5 0.001 1.9\n")
(out / "floor.rad").write_text("void polygon floor\n0\n0\n12 0 0 0  4 0 0  4 5 0  0 5 0\n")
(out / "inside.vf").write_text("rvu -vta -vp 2 4.8 1.2 -vd 0 -1 0 -vh 180 -vv 180\n")
(out / "cfsrad.toml").write_text("""
[model]
name = "example"
units = "m"
materials = ["materials.rad"]
scene = ["room.rad"]

[[window]]
name = "upper"
file = "upper.rad"
bsdf = "lumitop.xml"

[[grid]]
name = "workplane"
surface = "floor.rad"
height = 0.8
spacing = 0.5

[[view]]
name = "inside"
file = "inside.vf"

[site]
latitude = 46.52
longitude = 6.57
timezone = 1
""")
model = cfsrad.Model.load(out / "cfsrad.toml")
print(model)
report = model.check()  # oconv, the window's room side, sensors inside solids, ...
for w in report["windows"]:
    print(f"window {w['name']}: {w['area']:.2f} m², room side {w['room_normal']}")
for warning in report["warnings"]:
    print("warning:", warning)

# 4. One moment: the equinox noon, clear sky with sun (gensky, the engine's program), the
# CFS through cfsrad's mkillum. quick=True: small picture, few samples (drop it for figures
# you publish); out= keeps the files `cfsrad run --out` writes.
gensky, raypath = cfsrad.engine_program("gensky")
sky = subprocess.run([gensky, "3", "21", "12", "+s", "-a", "46.52", "-o", "-6.57", "-m", "-15"],
                     capture_output=True, text=True, check=True, env={"RAYPATH": raypath}).stdout
sky += ("skyfunc glow sky_glow 0 0 4 1 1 1 0\nsky_glow source sky 0 0 4 0 0 1 180\n"
        "skyfunc glow ground_glow 0 0 4 1 1 1 0\nground_glow source ground 0 0 4 0 0 -1 180\n")
moment = model.run(sky=sky, quick=True, out=out / "noon", progress=True)
print(moment)
lux, sensors = moment.illuminance["workplane"], moment.sensors["workplane"]
print(f"work plane: {len(lux)} sensors, {lux.min():.0f} .. {lux.max():.0f} lux, mean {lux.mean():.0f}")
rgb = moment.pictures["inside"]  # (height, width, 3) radiance, W/(sr m²)
luminance = 179 * (0.265 * rgb[..., 0] + 0.670 * rgb[..., 1] + 0.065 * rgb[..., 2])

fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
sc = ax[0].scatter(sensors[:, 0], sensors[:, 1], c=lux, marker="s", s=260, cmap="viridis")
ax[0].set(aspect="equal", title="illuminance at 0.8 m (lux), equinox noon", xlabel="x (m)", ylabel="y (m), façade at 0")
fig.colorbar(sc, ax=ax[0])
ax[1].imshow(np.log10(luminance + 1), cmap="gray")
ax[1].set(title="the room from the back (log10 cd/m²)")
ax[1].axis("off")
fig.tight_layout()
fig.savefig(out / "moment.png", dpi=120)
print("picture:", moment.hdr["inside"], moment.png["inside"])

# 5. A year: the same model hour by hour from a weather file, by cfsrad's daylight
# coefficients (the sun at its true position) against three-phase and five-phase, as
# `cfsrad annual --model`. Here a short "year" so that the script stays quick: a week
# around the equinox written as a WEA file (clear days and an overcast one, not a climate);
# give a real year instead (an EPW file, or "tmy3" for NREL's TMY3, fetched once) and drop
# quick=True for figures you publish.
lines = ["place Lausanne", "latitude 46.52", "longitude -6.57", "time_zone -15", "site_elevation 400",
         "weather_data_file_units 1"]
for day in range(18, 25):
    for h in range(24):
        s = max(0.0, np.sin(np.pi * (h + 0.5 - 6) / 12))
        dn, dh = (0, 230 * s) if day == 21 else (750 * s ** 0.5, 90 * s)
        lines.append(f"3 {day} {h + 0.5} {dn:.0f} {dh:.0f}")
(out / "week.wea").write_text("\n".join(lines) + "\n")
# No check hours (the hours ray-traced as the truth, `cfsrad annual --sunny-checks`): they
# are the slow part here (one sunny and one overcast hour were 185 of 311 s in one run);
# give sunny_checks=3 (say) to see each method's error against the truth in the report.
year = model.annual(out / "week.wea", quick=True, out=out / "week", progress=True, sunny_checks=0, overcast_checks=0)
print(year)
for method in year.methods:
    r = year.metrics[method]
    print(f"{method:>12}: DA {r['DA_mean']:.1f} %  sDA {r['sDA']:.1f} %  UDI {r['UDI_mean']:.1f} %  ASE {r['ASE']:.1f} %")
sensors = year.sensors("workplane")
mid = int(np.argmin(np.hypot(sensors[:, 0] - 2.0, sensors[:, 1] - 2.5)))  # the room's centre
fig, ax = plt.subplots(figsize=(9, 3.5))
for method in year.methods:
    ax.plot(year.hourly(method, "workplane")[:, mid], label=method, lw=1)  # (hours, sensors)
ax.set(xlabel="hour of the week (from 18 March, 0 h)", ylabel="lux",
       title=f"work plane at ({sensors[mid, 0]:.2f}, {sensors[mid, 1]:.2f}) m, hour by hour")
ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5))
fig.tight_layout()
fig.savefig(out / "year.png", dpi=120)
print("report:", year.report)
print("wrote", out)
