"""Shared set-up: the command line to compare with, and a converted synthetic data set."""

import os
import pathlib
import shutil
import signal
import subprocess
import sys
import textwrap
import time

import pytest

import cfsrad

REPO = pathlib.Path(__file__).resolve().parents[2]


def cli_path():
    """The `cfsrad` binary built from this tree (CFSRAD_BIN, else target/release, else PATH)."""
    for p in [os.environ.get("CFSRAD_BIN"), REPO / "target" / "release" / "cfsrad", shutil.which("cfsrad")]:
        if p and pathlib.Path(p).is_file():
            return str(p)
    pytest.fail("no cfsrad binary: build it with `cargo build --release --bins` or set CFSRAD_BIN")


@pytest.fixture(scope="session")
def cli():
    exe = cli_path()

    def run(*args, check=True, cwd=None):
        r = subprocess.run([exe, *map(str, args)], capture_output=True, text=True, cwd=cwd)
        if check and r.returncode != 0:
            raise AssertionError(f"cfsrad {' '.join(map(str, args))}: exit {r.returncode}\n{r.stderr}")
        return r

    return run


@pytest.fixture(scope="session")
def redirect_set(tmp_path_factory):
    """A synthetic upward-redirecting sample, all 145 incidences (`cfsrad synth --kind redirect`)."""
    d = tmp_path_factory.mktemp("redirect")
    return sorted(cfsrad.synth("redirect", d))


def run_engine(name, *args, cwd=None, stdin=None):
    """Runs one of the engine's programs as cfsrad runs it; returns its standard output."""
    exe, raypath = cfsrad.engine_program(name)
    env = dict(os.environ, RAYPATH=raypath)
    r = subprocess.run([exe, *map(str, args)], cwd=cwd, env=env, input=stdin, capture_output=True)
    assert r.returncode == 0, f"{name}: {r.stderr.decode()}"
    return r.stdout


def descendants(pid):
    """(pid, command) of every process below `pid`, from /proc."""
    kids = {}
    for p in pathlib.Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                stat = (p / "stat").read_text()
                ppid = int(stat.rsplit(")", 1)[1].split()[1])
                kids.setdefault(ppid, []).append((int(p.name), (p / "comm").read_text().strip()))
            except (OSError, ValueError, IndexError):
                pass
    out, todo = [], [pid]
    while todo:
        for k in kids.get(todo.pop(), []):
            out.append(k)
            todo.append(k[0])
    return out


def ctrl_c_leaves_nothing(d, tmp_path, call, step, programs):
    """Runs `cfsrad.Model.load("cfsrad.toml").<call>` (a Python expression's tail, given
    `progress=step`) in a child Python in the model folder `d`; sends it Ctrl-C once the
    progress line `step` was reported while one of `programs` runs below it; then checks that
    it exits 130 and leaves nothing: no output or temporary directory beside the model, no
    temporary file, no engine program still running."""
    tmp, status = tmp_path / "tmp", tmp_path / "steps.txt"
    tmp.mkdir()
    before = sorted(p.name for p in d.iterdir())
    script = textwrap.dedent(f"""
        import sys, cfsrad
        def step(s):
            with open({str(status)!r}, "a") as f:
                f.write(s + "\\n")
        try:
            cfsrad.Model.load("cfsrad.toml").{call}
        except KeyboardInterrupt:
            sys.exit(130)
        sys.exit(0)
    """)
    child = subprocess.Popen([sys.executable, "-c", script], cwd=d, env=dict(os.environ, TMPDIR=str(tmp)), stderr=subprocess.PIPE)
    deadline = time.time() + 300
    while not (status.exists() and step in status.read_text() and any(c in programs for _, c in descendants(child.pid))):
        assert child.poll() is None, f"it ended before it was interrupted: {child.stderr.read().decode()}"
        assert time.time() < deadline, f"never at '{step}' with one of {programs} running"
        time.sleep(0.05)
    seen = descendants(child.pid)
    assert any(p.name.startswith(".res.tmp-") for p in d.iterdir()), "no output was being written"
    child.send_signal(signal.SIGINT)  # to Python alone: cfsrad stops its children itself
    err = child.communicate(timeout=120)[1].decode()
    assert child.returncode == 130, err
    assert sorted(p.name for p in d.iterdir()) == before, "output (or a temporary directory) left beside the model"
    assert list(tmp.iterdir()) == [], "temporary files left"
    alive = [(p, c) for p, c in seen if pathlib.Path(f"/proc/{p}").exists() and pathlib.Path(f"/proc/{p}/comm").read_text().strip() == c]
    assert alive == [], f"still running after Ctrl-C: {alive}"
