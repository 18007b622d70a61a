"""The paper's workflow from Python: measured BTDF files -> BSDF matrix -> check -> one moment
in a room with a picture -> (a year, once Model.annual is there).

    pip install ./python matplotlib
    python examples/python/paper_workflow.py            # writes into ./cfsrad-python-example/

The "measurements" are a synthetic Lumitop-like data set (`cfsrad.synth`), so the script runs
anywhere; point `files` at your own IEA 21 files instead.
"""

import os
import pathlib
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import cfsrad

out = pathlib.Path("cfsrad-python-example").resolve()
out.mkdir(exist_ok=True)
os.chdir(out)  # mkillum finds d= files and writes its data files here, as the program does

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


# 3. One moment: a 4 x 5 x 3 m room, the CFS in the upper façade, noon at the equinox.
def engine(name, *args, stdin=None):
    """Runs one of the Radiance engine's programs (cfsrad installs it on first use)."""
    exe, raypath = cfsrad.engine_program(name)
    r = subprocess.run([exe, *map(str, args)], input=stdin, capture_output=True, cwd=out, env={"RAYPATH": raypath, "PATH": str(pathlib.Path(exe).parent)})
    if r.returncode != 0:
        raise RuntimeError(f"{name}: {r.stderr.decode()}")
    return r.stdout


(out / "sky.rad").write_bytes(engine("gensky", 3, 21, 12, "+s", "-a", 46.5, "-o", -6.6, "-m", -15)
                              + b"skyfunc glow sky_glow 0 0 4 1 1 1 0\nsky_glow source sky 0 0 4 0 0 1 180\n"
                              + b"skyfunc glow ground_glow 0 0 4 1 1 1 0\nground_glow source ground 0 0 4 0 0 -1 180\n")


def quad(name, *v):
    return f"white polygon {name}\n0\n0\n12 " + "  ".join(" ".join(map(str, p)) for p in v) + "\n"


# Walls, floor and ceiling; the façade (y = 0) has the opening x 0.5..3.5, z 1.9..2.8.
room = "void plastic white\n0\n0\n5 .6 .6 .6 0 0\n" + "".join([
    quad("floor", (0, 0, 0), (4, 0, 0), (4, 5, 0), (0, 5, 0)),
    quad("ceiling", (0, 0, 3), (0, 5, 3), (4, 5, 3), (4, 0, 3)),
    quad("back", (0, 5, 0), (4, 5, 0), (4, 5, 3), (0, 5, 3)),
    quad("left", (0, 0, 0), (0, 5, 0), (0, 5, 3), (0, 0, 3)),
    quad("right", (4, 0, 0), (4, 0, 3), (4, 5, 3), (4, 5, 0)),
    quad("facade_low", (0, 0, 0), (0, 0, 1.9), (4, 0, 1.9), (4, 0, 0)),
    quad("facade_top", (0, 0, 2.8), (0, 0, 3), (4, 0, 3), (4, 0, 2.8)),
    quad("facade_l", (0, 0, 1.9), (0, 0, 2.8), (0.5, 0, 2.8), (0.5, 0, 1.9)),
    quad("facade_r", (3.5, 0, 1.9), (3.5, 0, 2.8), (4, 0, 2.8), (4, 0, 1.9)),
])
(out / "room.rad").write_text(room)
# The CFS opening: our mkillum computes its light from the BSDF (d=), as in the paper; l+
# makes it a light, opaque to the sun's shadow rays (docs/mkillum.md: the sun must not pass twice).
(out / "upper.rad").write_text("#@mkillum i=void c=d d=lumitop.xml s=4000 l+\n"
                               "void polygon upper\n0\n0\n12 0.5 0.001 1.9  0.5 0.001 2.8  3.5 0.001 2.8  3.5 0.001 1.9\n")
(out / "open.oct").write_bytes(engine("oconv", "sky.rad", "room.rad"))
illum = cfsrad.mkillum(out / "open.oct", out / "upper.rad", ["-ab", "1"])
(out / "upper_illum.rad").write_text(illum)
(out / "lit.oct").write_bytes(engine("oconv", "sky.rad", "room.rad", "upper_illum.rad"))

# Illuminance on a work plane (rtrace -I), and a picture from the back of the room (quick
# settings: raise -ab and -ad for figures you publish).
x, y = np.meshgrid(np.arange(0.5, 4, 0.5), np.arange(0.5, 5, 0.5))
pts = np.column_stack([x.ravel(), y.ravel(), np.full(x.size, 0.8), np.zeros((x.size, 2)), np.ones(x.size)])
rgb = np.loadtxt(engine("rtrace", "-h", "-I", "-ab", 1, "-ad", 512, "-lw", 1e-3, "lit.oct",
                        stdin="\n".join(" ".join(map(str, p)) for p in pts).encode()).decode().splitlines())
lux = 179 * (0.265 * rgb[:, 0] + 0.670 * rgb[:, 1] + 0.065 * rgb[:, 2])
hdr = engine("rpict", "-vta", "-vp", 2, 4.8, 1.2, "-vd", 0, -1, 0, "-vh", 180, "-vv", 180, "-x", 200, "-y", 200,
             "-ab", 1, "-ad", 256, "lit.oct")
(out / "moment.hdr").write_bytes(hdr)
res = engine("getinfo", "-d", stdin=hdr).decode().split()
h, w = int(res[-3]), int(res[-1])
pix = np.frombuffer(engine("pvalue", "-h", "-H", "-o", "-b", "-dd", stdin=hdr), dtype=np.float64).reshape(h, w)

fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
im = ax[0].imshow(lux.reshape(x.shape), origin="lower", extent=[0.25, 3.75, 0.25, 4.75], cmap="viridis")
ax[0].set(title="illuminance at 0.8 m (lux), equinox noon", xlabel="x (m)", ylabel="y (m), façade at 0")
fig.colorbar(im, ax=ax[0])
ax[1].imshow(np.log10(pix * 179 + 1), cmap="gray")
ax[1].set(title="the room from the back (log10 luminance)")
ax[1].axis("off")
fig.tight_layout()
fig.savefig(out / "moment.png", dpi=120)
print(f"work plane: {lux.min():.0f} .. {lux.max():.0f} lux")

# 4. A year: the same room as a model (cfsrad.toml), its year of daylight with the sun at
# its true position, and the metrics.
if hasattr(cfsrad.Model, "annual"):
    (out / "grid.pts").write_text("\n".join(" ".join(map(str, p)) for p in pts) + "\n")
    (out / "cfsrad.toml").write_text(
        '[model]\nname = "example"\nunits = "m"\nmaterials = []\nscene = ["room.rad"]\n\n'
        '[[window]]\nname = "upper"\nfile = "upper.rad"\nbsdf = "lumitop.xml"\n\n'
        '[[grid]]\nname = "workplane"\nfile = "grid.pts"\n')
    model = cfsrad.Model.load(out / "cfsrad.toml")
    print(model.check()["windows"])
    year = model.annual("tmy3", quick=True)
    print(year.metrics)
    hourly = year.hourly("cfs", "workplane")  # (hours, sensors), lux
    fig, ax = plt.subplots(figsize=(8, 3))
    ax.imshow(hourly.mean(axis=1).reshape(365, 24).T, aspect="auto", origin="lower", cmap="magma")
    ax.set(xlabel="day", ylabel="hour", title="mean work-plane illuminance over the year")
    fig.savefig(out / "year.png", dpi=120)
else:
    print("this cfsrad has no Model.annual yet: the year is `cfsrad annual --weather tmy3` for now")
print("wrote", out)
