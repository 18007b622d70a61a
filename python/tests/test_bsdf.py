"""Bsdf from Python against the command line on the same input; shapes and orientation."""

import json

import numpy as np
import pytest

import cfsrad


def test_convert_writes_the_cli_file_byte_for_byte(tmp_path, cli, redirect_set):
    py = cfsrad.convert(redirect_set)
    py.save(tmp_path / "py.xml")
    cli("convert", "-q", "-o", tmp_path / "cli.xml", *redirect_set)
    assert (tmp_path / "py.xml").read_bytes() == (tmp_path / "cli.xml").read_bytes()
    # In memory the values are f64; the file keeps the shortest decimal of each f32.
    back = cfsrad.Bsdf.load(tmp_path / "cli.xml").matrix()
    np.testing.assert_allclose(py.matrix(), back, rtol=6e-8, atol=0)
    assert py.report["incidences"], py.report.keys()


def test_check_is_the_dict_cli_check_json_prints(tmp_path, cli, redirect_set):
    p = tmp_path / "r.xml"
    cli("convert", "-q", "--basis", "tregenza", "-o", p, *redirect_set)
    want = json.loads(cli("check", "--json", p).stdout)
    assert cfsrad.Bsdf.load(p).check() == want
    # Options reach the library as the CLI's flags do.
    want = json.loads(cli("check", "--json", "--tolerance", "1e-9", "--clamp-negative", p).stdout)
    assert cfsrad.Bsdf.load(p).check(tolerance=1e-9, clamp_negative=True) == want


def test_rebin_is_cli_rebin(tmp_path, cli, redirect_set):
    p = tmp_path / "r.xml"
    cli("convert", "-q", "-o", p, *redirect_set)
    cli("rebin", p, "-o", tmp_path / "cli_kf.xml", "--basis", "kf")
    cfsrad.Bsdf.load(p).rebin("kf").save(tmp_path / "py_kf.xml")
    assert (tmp_path / "py_kf.xml").read_bytes() == (tmp_path / "cli_kf.xml").read_bytes()


def test_shapes_follow_the_bases(redirect_set):
    b = cfsrad.convert(redirect_set)  # epfl: 145 EPFL/Tregenza columns, 1297 EPFL/5deg rows
    m = b.matrix()
    assert m.shape == (1297, 145) == (len(b.basis_out), len(b.basis_in))
    for basis in (b.basis_in, b.basis_out):
        n = len(basis)
        assert basis.directions.shape == (n, 3)
        assert basis.proj_solid_angle.shape == (n,)
        np.testing.assert_allclose(np.linalg.norm(basis.directions, axis=1), 1.0, rtol=1e-12)
        assert (basis.directions[:, 2] > 0).all()  # the BSDF frame: z into the room
        assert abs(basis.proj_solid_angle.sum() - np.pi) < 1e-9


def test_columns_are_incidences_rows_are_outgoing(redirect_set):
    """The redirecting sample turns light going down into light going up: for every incident
    column whose light propagates downward (y < 0 in the BSDF frame, y = up), the peak row
    is the same direction with y mirrored. Rows and columns swapped would fail this."""
    b = cfsrad.convert(redirect_set)
    m, din, dout = b.matrix(), b.basis_in.directions, b.basis_out.directions
    down = np.where((din[:, 1] < -0.2) & (din[:, 2] > 0.3))[0]
    assert len(down) > 20
    for i in down:
        o = int(np.argmax(m[:, i]))
        want = din[i] * np.array([1.0, -1.0, 1.0])
        angle = np.degrees(np.arccos(np.clip(dout[o] @ want, -1, 1)))
        assert dout[o, 1] > 0 and angle < 8.0, (i, o, angle)
    # Each column holds the sample's transmittance (0.6): Σ_o f(o, i) Ω_proj(o).
    tau = b.basis_out.proj_solid_angle @ m
    np.testing.assert_allclose(tau[down], 0.6, rtol=1e-6)


def test_a_bad_file_raises_with_file_and_line(tmp_path, cli, redirect_set):
    p = tmp_path / "r.xml"
    cli("convert", "-q", "--basis", "tregenza", "-o", p, *redirect_set)
    lines = p.read_text().splitlines()
    k = next(n for n, l in enumerate(lines) if "<ScatteringData>" in l)
    lines[k + 1] = "0.1 zero 0.3" + lines[k + 1]
    bad = tmp_path / "bad.xml"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(cfsrad.Error) as e:
        cfsrad.Bsdf.load(bad)
    assert f"{bad}:{k + 2}:" in str(e.value)
    # The command line's message, word for word.
    r = cli("check", bad, check=False)
    assert r.returncode == 1
    assert r.stderr.strip() == f"cfsrad: {e.value}"


def test_a_bad_iea21_file_raises_with_file_and_line(tmp_path, redirect_set):
    src = redirect_set[3]
    lines = open(src).read().splitlines()
    k = next(n for n, l in enumerate(lines) if l.strip() and not l.startswith("#"))
    lines[k] = "not numbers at all"
    bad = tmp_path / "bad.txt"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(cfsrad.Error, match=rf"{bad}:{k + 1}:"):
        cfsrad.convert([bad])


def test_an_unknown_basis_is_an_error(redirect_set):
    with pytest.raises(cfsrad.Error, match="tregenza|basis"):
        cfsrad.convert(redirect_set, basis="nonsense")
