"""cfsrad.Model: a box room loaded and checked as the library does it."""

import numpy as np
import pytest

import cfsrad


def box_model(d, redirect_set):
    """A 4 x 5 x 3 m room, a façade window at y = 0 whose polygon faces out of the room,
    the redirecting sample as its CFS, a floor grid."""
    (d / "materials.rad").write_text("void plastic white\n0\n0\n5 .6 .6 .6 0 0\n")
    # The room facing in, its south wall (y = 0) with an opening for the window (x 1..3,
    # z 1..2): the outer loop, then the hole the other way round, joined by a seam (as
    # tests/model.rs; a window with no opening behind it gets a warning).
    def poly(name, pts):
        return f"white polygon {name}\n0\n0\n{3 * len(pts)} " + " ".join(f"{x} {y} {z}" for x, y, z in pts) + "\n"
    room = [
        poly("floor", [(0, 0, 0), (4, 0, 0), (4, 5, 0), (0, 5, 0)]),
        poly("ceiling", [(0, 0, 3), (0, 5, 3), (4, 5, 3), (4, 0, 3)]),
        poly("north", [(0, 5, 0), (4, 5, 0), (4, 5, 3), (0, 5, 3)]),
        poly("west", [(0, 0, 0), (0, 5, 0), (0, 5, 3), (0, 0, 3)]),
        poly("east", [(4, 0, 0), (4, 0, 3), (4, 5, 3), (4, 5, 0)]),
        poly("south", [(0, 0, 0), (0, 0, 3), (4, 0, 3), (4, 0, 0), (1, 0, 1), (3, 0, 1), (3, 0, 2), (1, 0, 2), (1, 0, 1), (4, 0, 0)]),
    ]
    (d / "room.rad").write_text("".join(room))
    (d / "win.rad").write_text("void polygon win\n0\n0\n12 1 0.001 1  3 0.001 1  3 0.001 2  1 0.001 2\n")
    (d / "floor.rad").write_text("void polygon f\n0\n0\n12 0 0 0 4 0 0 4 5 0 0 5 0\n")
    cfsrad.convert(redirect_set, basis="klems-full").save(d / "cfs.xml")
    toml = (
        '[model]\nname = "box"\nunits = "m"\nmaterials = ["materials.rad"]\nscene = ["room.rad"]\n\n'
        '[[window]]\nname = "south"\nfile = "win.rad"\nbsdf = "cfs.xml"\n\n'
        '[[grid]]\nname = "floor"\nsurface = "floor.rad"\nheight = 0.8\nspacing = 1.0\n'
    )
    (d / "cfsrad.toml").write_text(toml)
    return d / "cfsrad.toml"


def test_load_and_check(tmp_path, redirect_set):
    m = cfsrad.Model.load(box_model(tmp_path, redirect_set))
    assert m.name == "box" and m.units == "m"
    assert m.grids == ["floor"]
    s = m.sensors("floor")
    assert s.shape == (20, 6)
    assert (s[:, 5] == 1).all() and np.allclose(s[:, 2], 0.8)
    rep = m.check()
    assert rep["warnings"] == []
    (w,) = rep["windows"]
    assert w["name"] == "south" and abs(w["area"] - 2.0) < 1e-12
    # The polygon as written faces -y; the geometry says the room is on +y.
    assert w["room_normal"][1] > 0.99
    assert m.windows[0]["room_normal"][1] > 0.99
    assert rep["grids"] == [{"name": "floor", "sensors": 20, "outside": 0, "in_solid": 0}]


def test_a_bad_model_raises_with_file_and_line(tmp_path, redirect_set):
    p = box_model(tmp_path, redirect_set)
    t = p.read_text().replace('file = "win.rad"', 'file = "nowhere.rad"')
    p.write_text(t)
    line = next(n for n, l in enumerate(t.splitlines(), 1) if "nowhere" in l)
    with pytest.raises(cfsrad.Error, match=rf"cfsrad\.toml:{line}:.*nowhere\.rad"):
        cfsrad.Model.load(p)


def test_an_undefined_modifier_is_located(tmp_path, redirect_set):
    p = box_model(tmp_path, redirect_set)
    (tmp_path / "room.rad").write_text("\n\nmissing polygon q\n0\n0\n9 0 0 0 1 0 0 1 1 0\n")
    m = cfsrad.Model.load(p)
    with pytest.raises(cfsrad.Error, match=r"room\.rad:3:.*missing"):
        m.check()
