"""cfsrad.mkillum against the mkillum program; Ctrl-C leaves nothing behind."""

import os
import pathlib
import signal
import subprocess
import sys
import textwrap
import time

import pytest

import cfsrad
from conftest import REPO, descendants, run_engine

SKY = "void glow sky_glow\n0\n0\n4 1 1 1 0\nsky_glow source sky\n0\n0\n4 0 1 0 180\n"


def window_input(samples):
    return f"#@mkillum d=w.xml s={samples} c=d\nvoid polygon win\n0\n0\n12 0 0 1  1 0 1  1 0 2  0 0 2\n"


def work_dir(d, redirect_set, samples):
    """A BSDF (the redirecting sample, 145 x 145), a sky, the input and its octree in `d`."""
    d.mkdir(parents=True, exist_ok=True)
    cfsrad.convert(redirect_set, basis="tregenza").save(d / "w.xml")
    (d / "sky.rad").write_text(SKY)
    (d / "in.rad").write_text(window_input(samples))
    (d / "scene.oct").write_bytes(run_engine("oconv", "sky.rad", cwd=d))
    return d


def mkillum_bin():
    p = os.environ.get("CFSRAD_MKILLUM") or REPO / "target" / "release" / "mkillum"
    if not pathlib.Path(p).is_file():
        pytest.fail("no mkillum binary: build it with `cargo build --release --bins`")
    return str(p)


def test_mkillum_returns_what_the_program_writes(tmp_path, redirect_set, monkeypatch):
    a = work_dir(tmp_path / "a", redirect_set, 2000)
    b = work_dir(tmp_path / "b", redirect_set, 2000)
    want = subprocess.run([mkillum_bin(), "-ab", "0", "scene.oct"], stdin=open(b / "in.rad"), cwd=b, capture_output=True)
    assert want.returncode == 0, want.stderr.decode()
    monkeypatch.chdir(a)
    got = cfsrad.mkillum("scene.oct", "in.rad", ["-ab", "0"])
    assert got == want.stdout.decode()
    assert "win" in got
    # The data files it wrote are the program's too.
    written = sorted(p.name for p in a.iterdir())
    assert written == sorted(p.name for p in b.iterdir())
    for n in written:
        assert (a / n).read_bytes() == (b / n).read_bytes(), n
    # Radiance text works as input as well as a path.
    c = work_dir(tmp_path / "c", redirect_set, 2000)
    monkeypatch.chdir(c)
    assert cfsrad.mkillum("scene.oct", window_input(2000), ["-ab", "0"]) == got


def test_an_mkillum_error_raises_with_file_and_line(tmp_path, redirect_set, monkeypatch):
    d = work_dir(tmp_path, redirect_set, 100)
    (d / "bad.rad").write_text("#@mkillum d=nowhere.xml\nvoid polygon win\n0\n0\n12 0 0 1  1 0 1  1 0 2  0 0 2\n")
    monkeypatch.chdir(d)
    with pytest.raises(cfsrad.Error, match=r"bad\.rad, line 2: .*nowhere\.xml") as e:
        cfsrad.mkillum("scene.oct", "bad.rad", ["-ab", "0"])
    # The program's message, word for word (mkillum says "file, line N" as upstream does).
    r = subprocess.run([mkillum_bin(), "-ab", "0", "scene.oct", "<", "bad.rad"], cwd=d, capture_output=True, text=True)
    assert r.returncode == 1 and r.stderr.strip() == f"mkillum: fatal - {e.value}"
    assert sorted(p.name for p in d.iterdir()) == ["bad.rad", "in.rad", "scene.oct", "sky.rad", "w.xml"]


def test_ctrl_c_stops_mkillum_and_leaves_nothing(tmp_path, redirect_set):
    d = work_dir(tmp_path / "work", redirect_set, 2_000_000)
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    before = sorted(p.name for p in d.iterdir())
    script = textwrap.dedent("""
        import sys, cfsrad
        try:
            cfsrad.mkillum("scene.oct", "in.rad", ["-n", "2", "-ab", "0"])
        except KeyboardInterrupt:
            sys.exit(130)
        sys.exit(0)
    """)
    child = subprocess.Popen([sys.executable, "-c", script], cwd=d, env=dict(os.environ, TMPDIR=str(tmp)), stderr=subprocess.PIPE)
    deadline = time.time() + 120
    while sum(1 for _, c in descendants(child.pid) if c == "rtrace") < 2:
        assert child.poll() is None, child.stderr.read().decode()
        assert time.time() < deadline, "the rtrace processes never started"
        time.sleep(0.05)
    seen = descendants(child.pid)
    child.send_signal(signal.SIGINT)  # to Python alone: cfsrad must stop its children itself
    err = child.communicate(timeout=120)[1].decode()
    assert child.returncode == 130, err
    assert sorted(p.name for p in d.iterdir()) == before, "files appeared in the working directory"
    assert list(tmp.iterdir()) == [], "temporary files left"
    alive = [(p, c) for p, c in seen if pathlib.Path(f"/proc/{p}").exists() and (pathlib.Path(f"/proc/{p}/comm").read_text().strip() == c)]
    assert alive == [], f"still running after Ctrl-C: {alive}"
