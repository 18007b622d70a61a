"""Model.annual: a (short) year from Python, against `cfsrad annual --model` on the same input;
and Model.run's weather=/at= against `cfsrad run --weather --at`."""

import json
import math
import os
import pathlib

import numpy as np
import pytest

import cfsrad
from conftest import ctrl_c_leaves_nothing
from test_model import box_model

# Two days at Lausanne: 21 March clear (direct sun through the south CFS from 8 to 16 h),
# 22 March overcast (diffuse only); 48 hours, so hours ≠ sensors (20).
HEADER = "place Lausanne\nlatitude 46.52\nlongitude -6.57\ntime_zone -15\nsite_elevation 400\nweather_data_file_units 1\n"
CHEAP = dict(sunny_checks=1, overcast_checks=0)
CHEAP_CLI = ["--quick", "--sunny-checks", "1", "--overcast-checks", "0"]


def weather_text():
    lines = []
    for day, clear in [(21, True), (22, False)]:
        for h in range(24):
            t = h + 0.5
            s = max(0.0, math.sin(math.pi * (t - 6) / 12))
            dn, dh = (round(750 * s ** 0.5), round(90 * s)) if clear else (0, round(220 * s))
            lines.append(f"3 {day} {t} {dn if s > 0 else 0} {dh}")
    return HEADER + "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def year(tmp_path_factory, redirect_set, cli):
    """The box room's two days, by the CLI and by Model.annual (out=), with the steps seen."""
    d = tmp_path_factory.mktemp("annual")
    toml = box_model(d, redirect_set)
    wea = d / "two.wea"
    wea.write_text(weather_text())
    cli("annual", "--model", toml, "--weather", wea, *CHEAP_CLI, "--out", d / "cli")
    steps = []
    # As a pip user has it (test_run does the same): no mkillum binary named, so the check
    # hour's truth runs the package's `cfsrad-mkillum` script, named for the call alone.
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv("CFSRAD_MKILLUM", raising=False)
        a = cfsrad.Model.load(toml).annual(wea, quick=True, out=d / "py", progress=steps.append, **CHEAP)
        assert "CFSRAD_MKILLUM" not in os.environ
    return d, a, steps


def cli_csv(d, method, grid):
    return np.loadtxt(d / "cli" / method / f"{grid}.csv", delimiter=",", skiprows=1)


def test_annual_gives_the_cli_hourly_values(year):
    d, a, steps = year
    assert steps[0] == "reading the weather" and steps[1].startswith("the year: 48 hours") and steps[-1] == "reading the results"
    assert a.methods == ["cfsrad", "three-phase", "five-phase"] and a.grids == ["floor"]
    assert a.out == str(d / "py") and a.report == str(d / "py" / "report.html")
    assert pathlib.Path(a.report).is_file()
    for m in a.methods:
        cli = cli_csv(d, m, "floor")
        e = a.hourly(m, "floor")
        assert e.dtype == np.float64
        np.testing.assert_array_equal(e, cli[:, 3:])
        np.testing.assert_array_equal(a.hours, cli[:, :3])
        # The Python run's files are the CLI's, byte for byte (every run is -u-).
        assert (d / "py" / m / "floor.csv").read_bytes() == (d / "cli" / m / "floor.csv").read_bytes()
    np.testing.assert_array_equal(a.sensors("floor"), np.loadtxt(d / "cli" / "sensors" / "floor.pts"))
    assert a.hourly("cfsrad", "floor").max() > 100, "the clear day lit nothing"


def test_annual_orientation_is_hours_by_sensors(year):
    d, a, _ = year
    e = a.hourly("cfsrad", "floor")
    assert e.shape == (48, 20) and a.sensors("floor").shape == (20, 6) and a.hours.shape == (48, 3)
    # Row h is the file's hour h: 21 March, hour label 13 (12:30), is row 12 of the CLI's
    # file; its values are that line's, and a night hour's row is dark.
    lines = (d / "cli" / "cfsrad" / "floor.csv").read_text().splitlines()
    header, rows = lines[0].split(","), lines[1:]
    assert header[:4] == ["month", "day", "hour", "s0"] and len(header) == 3 + 20
    k = next(i for i, r in enumerate(rows) if r.startswith("3,21,13,"))
    assert list(a.hours[k]) == [3, 21, 13] and k == 12
    np.testing.assert_array_equal(e[k], [float(x) for x in rows[k].split(",")[3:]])
    assert e[k].min() > 0 and np.all(e[0] == 0)
    # Column s is sensor s: the CLI's column `s7` over the 48 hours.
    np.testing.assert_array_equal(e[:, 7], [float(r.split(",")[3 + 7]) for r in rows])


def test_annual_metrics_are_annual_json(year):
    d, a, _ = year
    mine = json.loads((d / "py" / "annual.json").read_text())
    assert a.metrics == mine["methods"] and a.results["hours"] == 48 and a.results["sensors"] == 20
    # The check hour ran (mkillum and rtrace, the truth) and agrees with the CLI's.
    assert len(mine["check_hours"]) == 1 and mine["check_hours"] == json.loads((d / "cli" / "annual.json").read_text())["check_hours"]

    def no_times(methods):
        return {m: {k: v for k, v in r.items() if k not in ("wall_s", "cpu_s")} for m, r in methods.items()}

    cli = json.loads((d / "cli" / "annual.json").read_text())
    assert no_times(a.metrics) == no_times(cli["methods"])
    assert set(a.metrics["cfsrad"]) >= {"DA_mean", "sDA", "UDI_mean", "ASE", "grids"}
    assert a.metrics["cfsrad"]["grids"]["floor"]["DA_mean"] == cli["methods"]["cfsrad"]["grids"]["floor"]["DA_mean"]


def test_annual_errors_raise_with_file_and_line(tmp_path, redirect_set):
    toml = box_model(tmp_path, redirect_set)
    bad = tmp_path / "bad.wea"
    lines = weather_text().splitlines()
    lines[8] = "3 21 2.5 -40 0"
    bad.write_text("\n".join(lines) + "\n")
    m = cfsrad.Model.load(toml)
    before = sorted(p.name for p in tmp_path.iterdir())
    with pytest.raises(cfsrad.Error, match=r"bad\.wea:9: direct normal irradiance must be 0\.\.1500"):
        m.annual(bad, quick=True, out=tmp_path / "res")
    with pytest.raises(cfsrad.Error, match=r"nowhere\.epw"):
        m.annual(tmp_path / "nowhere.epw", out=tmp_path / "res")
    with pytest.raises(cfsrad.Error, match=r"bounces: not a setting of Model\.annual"):
        m.annual(bad, bounces=3)
    with pytest.raises(cfsrad.Error, match=r"no CFS window 'north'"):
        (tmp_path / "two.wea").write_text(weather_text())
        m.annual(tmp_path / "two.wea", quick=True, variants={"north": tmp_path / "cfs.xml"}, out=tmp_path / "res", **CHEAP)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(before + ["two.wea"])


def test_ctrl_c_during_a_year_leaves_no_output(tmp_path, redirect_set):
    d = tmp_path / "model"
    d.mkdir()
    box_model(d, redirect_set)
    (d / "two.wea").write_text(weather_text())
    # Interrupted while one of the engine's ray tracers runs for the year.
    ctrl_c_leaves_nothing(d, tmp_path, 'annual("two.wea", quick=True, out="res", progress=step)', "the year", ("rcontrib", "rtrace"))


def test_run_at_an_hour_of_a_weather_file_gives_the_cli_numbers(tmp_path, redirect_set, cli):
    toml = box_model(tmp_path, redirect_set)
    wea = tmp_path / "two.wea"
    wea.write_text(weather_text())
    cli("run", "--model", toml, "--weather", wea, "--at", "3/21/13", "--quick", "--no-progress", "--out", tmp_path / "cli")
    r = cfsrad.Model.load(toml).run(weather=wea, at="3/21/13", quick=True, out=tmp_path / "py")
    lux = r.illuminance["floor"]
    csv = (tmp_path / "cli" / "floor.csv").read_text()
    assert lux.shape == (20,) and lux.min() > 0
    assert [f"{v:.3f}" for v in lux] == [line.rsplit(",", 1)[1] for line in csv.splitlines()[1:]]
    assert pathlib.Path(r.csv["floor"]).read_text() == csv
    cli_results = json.loads((tmp_path / "cli" / "results.json").read_text())
    assert r.results["sky"] == cli_results["sky"] and "gendaylit" in json.dumps(r.results["sky"])
    # Another hour of the same file is another sky: the overcast day gives other numbers.
    other = cfsrad.Model.load(toml).run(weather=wea, at="3/22/13", quick=True)
    assert not np.array_equal(other.illuminance["floor"], lux)
    with pytest.raises(cfsrad.Error, match=r"3/21/3"):
        cfsrad.Model.load(toml).run(weather=wea, at="3/21/3", quick=True)
