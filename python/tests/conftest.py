"""Shared set-up: the command line to compare with, and a converted synthetic data set."""

import os
import pathlib
import shutil
import subprocess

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
