"""Model.run: one moment from Python, against `cfsrad run` on the same model and sky."""

import json
import pathlib

import numpy as np
import pytest

import cfsrad
from conftest import ctrl_c_leaves_nothing, run_engine
from test_model import box_model

GLOWS = (
    "skyfunc glow sky_glow\n0\n0\n4 1 1 1 0\n\nsky_glow source sky\n0\n0\n4 0 0 1 180\n\n"
    "skyfunc glow ground_glow\n0\n0\n4 1 1 1 0\n\nground_glow source ground\n0\n0\n4 0 0 -1 180\n"
)


def box_with_view(d, redirect_set):
    """test_model's box room (a CFS window in the south façade, a 20-sensor floor grid),
    a view from the back of the room, and a clear equinox noon sky (the sun in the window)."""
    toml = box_model(d, redirect_set)
    (d / "inside.vf").write_text("rvu -vtv -vp 2 4.8 1.5 -vd 0 -1 -0.1 -vh 70 -vv 55\n")
    toml.write_text(toml.read_text() + '\n[[view]]\nname = "inside"\nfile = "inside.vf"\n')
    sky = run_engine("gensky", 3, 21, 12, "+s", "-a", 46.5, "-o", -6.6, "-m", -15).decode() + GLOWS
    (d / "sky.rad").write_text(sky)
    return toml, d / "sky.rad"


def pixels(hdr):
    """A Radiance picture as (height, width, 3), by the engine's pvalue (row 0 at the top)."""
    res = run_engine("getinfo", "-d", hdr).decode().split()
    h, w = int(res[-3]), int(res[-1])
    raw = run_engine("pvalue", "-h", "-H", "-o", "-df", hdr)
    return np.frombuffer(raw, dtype=np.float32).reshape(h, w, 3)


def test_run_gives_the_cli_numbers(tmp_path, redirect_set, cli, monkeypatch):
    toml, sky = box_with_view(tmp_path, redirect_set)
    cli("run", "--model", toml, "--sky", sky, "--quick", "--no-progress", "--out", tmp_path / "cli")
    # As a pip user has it: no mkillum binary named, so the scene build runs the package's
    # `cfsrad-mkillum` script (the CLI above ran the binary beside it).
    monkeypatch.delenv("CFSRAD_MKILLUM", raising=False)
    steps = []
    r = cfsrad.Model.load(toml).run(sky=sky, quick=True, out=tmp_path / "py", progress=steps.append)
    assert steps == ["checking the model", "building the scene (mkillum)", "rtrace grid floor (20 sensors)", "rpict view inside", "writing outputs"]
    assert r.method == "mkillum" and r.out == str(tmp_path / "py")

    lux = r.illuminance["floor"]
    assert lux.shape == (20,) and r.sensors["floor"].shape == (20, 6)
    assert lux.min() > 0
    cli_csv = (tmp_path / "cli" / "floor.csv").read_text()
    # The CLI's numbers, to its print precision, and its file byte for byte.
    assert [f"{v:.3f}" for v in lux] == [line.rsplit(",", 1)[1] for line in cli_csv.splitlines()[1:]]
    assert pathlib.Path(r.csv["floor"]).read_text() == cli_csv
    np.testing.assert_array_equal(r.sensors["floor"], np.loadtxt(tmp_path / "cli" / "floor.csv", delimiter=",", skiprows=1)[:, :6])

    cli_results = json.loads((tmp_path / "cli" / "results.json").read_text())
    (view,) = cli_results["views"]
    pic = r.pictures["inside"]
    # --quick: within 200 x 150, rpict keeping the view's aspect; (height, width, 3).
    assert pic.shape == (view["height"], view["width"], 3) and pic.dtype == np.float32
    assert view["width"] == 200 and view["height"] <= 150
    cli_hdr = tmp_path / "cli" / "inside.hdr"
    assert pathlib.Path(r.hdr["inside"]).read_bytes() == cli_hdr.read_bytes()
    np.testing.assert_array_equal(pic, pixels(cli_hdr))
    assert pathlib.Path(r.png["inside"]).read_bytes() == (tmp_path / "cli" / "inside.png").read_bytes()

    assert r.results["grids"] == cli_results["grids"]
    assert r.results["sky"] == cli_results["sky"]

    # Without out=: the same numbers, no file kept.
    again = cfsrad.Model.load(toml).run(sky=sky.read_text(), quick=True)
    np.testing.assert_array_equal(again.illuminance["floor"], lux)
    np.testing.assert_array_equal(again.pictures["inside"], pic)
    assert again.out is None and again.hdr == {} and again.csv == {}


def test_run_errors_raise_with_the_cli_message(tmp_path, redirect_set, cli):
    toml, sky = box_with_view(tmp_path, redirect_set)
    m = cfsrad.Model.load(toml)
    with pytest.raises(cfsrad.Error, match=r"nowhere\.rad: cannot read the sky file"):
        m.run(sky=tmp_path / "nowhere.rad")
    with pytest.raises(cfsrad.Error, match=r"give sky="):
        m.run()
    with pytest.raises(cfsrad.Error, match=r"at='MONTH/DAY/HOUR'"):
        m.run(weather=tmp_path / "x.epw")
    with pytest.raises(cfsrad.Error, match=r"method 'fast': expected mkillum, bsdf or auto"):
        m.run(sky=sky, method="fast")
    with pytest.raises(cfsrad.Error, match=r"--variant south=.*gone\.xml"):
        m.run(sky=sky, variants={"south": tmp_path / "gone.xml"})
    with pytest.raises(ValueError, match="stop here"):
        m.run(sky=sky, quick=True, out=tmp_path / "res", progress=lambda s: (_ for _ in ()).throw(ValueError("stop here")))
    assert not (tmp_path / "res").exists()
    # A model error: the CLI's file:line message, and no output (nor a temporary one) beside it.
    (tmp_path / "room.rad").write_text("\n\nmissing polygon q\n0\n0\n9 0 0 0 1 0 0 1 1 0\n")
    before = sorted(p.name for p in tmp_path.iterdir())
    with pytest.raises(cfsrad.Error, match=r"room\.rad:3:.*missing") as e:
        cfsrad.Model.load(toml).run(sky=sky, quick=True, out=tmp_path / "res")
    r = cli("run", "--model", toml, "--sky", sky, "--quick", "--no-progress", "--out", tmp_path / "res", check=False)
    assert r.returncode != 0 and r.stderr.strip().endswith(str(e.value))
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_ctrl_c_during_a_run_leaves_no_output(tmp_path, redirect_set):
    d = tmp_path / "model"
    d.mkdir()
    box_with_view(d, redirect_set)
    # Full settings (mkillum s=40000, a 400 x 300 picture at -ab 2): interrupted once the
    # scene is being built (the output's temporary directory holds the work by then), while
    # an engine program runs (mkillum's rtrace, else the grid's rtrace or rpict).
    ctrl_c_leaves_nothing(d, tmp_path, 'run(sky="sky.rad", out="res", progress=step)', "building the scene", ("rtrace", "rpict"))


def test_run_with_your_ambient_settings_gives_the_cli_numbers(tmp_path, redirect_set, cli):
    toml = box_model(tmp_path, redirect_set)  # no view: the grid alone
    sky = tmp_path / "sky.rad"
    sky.write_text(run_engine("gensky", 3, 21, 12, "+s", "-a", 46.5, "-o", -6.6, "-m", -15).decode() + GLOWS)
    cli("run", "--model", toml, "--sky", sky, "--quick", "--ab", 1, "--ad", 128, "--no-progress", "--out", tmp_path / "cli")
    m = cfsrad.Model.load(toml)
    r = m.run(sky=sky, quick=True, ab=1, ad=128)
    csv = (tmp_path / "cli" / "floor.csv").read_text()
    assert [f"{v:.3f}" for v in r.illuminance["floor"]] == [line.rsplit(",", 1)[1] for line in csv.splitlines()[1:]]
    grid = r.results["settings"]["grid"]
    assert "-ab 1" in grid and "-ad 128" in grid
    assert grid == json.loads((tmp_path / "cli" / "results.json").read_text())["settings"]["grid"]
    # --quick's own -ab 2 lights the room more (one more bounce): other numbers.
    default = m.run(sky=sky, quick=True)
    assert "-ab 2" in default.results["settings"]["grid"]
    assert default.illuminance["floor"].mean() > r.illuminance["floor"].mean()
    # The reflection carried by the emitter: the command line's numbers too.
    cli("run", "--model", toml, "--sky", sky, "--quick", "--ab", 1, "--ad", 128, "--reflection", "emitter", "--no-progress", "--out", tmp_path / "cli_e")
    e = m.run(sky=sky, quick=True, ab=1, ad=128, reflection="emitter")
    csv = (tmp_path / "cli_e" / "floor.csv").read_text()
    assert [f"{v:.3f}" for v in e.illuminance["floor"]] == [line.rsplit(",", 1)[1] for line in csv.splitlines()[1:]]
    assert e.results["settings"]["reflection"]["emitter"]["passes"] == 2
    assert r.results["settings"]["reflection"] == "layer"
    with pytest.raises(cfsrad.Error, match=r"reflection='mirror': expected 'layer' or 'emitter'"):
        m.run(sky=sky, quick=True, reflection="mirror")
    with pytest.raises(cfsrad.Error, match=r"aa: not a setting of Model\.run \(ab, ad\)"):
        m.run(sky=sky, quick=True, aa=0.1)
    with pytest.raises(cfsrad.Error, match=r"ab=-1: expected a whole number"):
        m.run(sky=sky, quick=True, ab=-1)
