"""cfsrad: complex fenestration systems (CFS) in Radiance from measured BTDF data.

The Python face of the cfsrad Rust library (the same code as the ``cfsrad`` command line):

- ``convert(paths, basis="epfl") -> Bsdf``: IEA 21 goniophotometer files to a BSDF matrix
  (145 EPFL/Tregenza incidences x 1297 EPFL/5deg outgoing patches by default);
- ``Bsdf.load(path)``, ``.save(path)``, ``.matrix(block="tf")`` (a numpy array of shape
  (outgoing patches, incident patches)), ``.basis_in`` / ``.basis_out`` (``.directions``,
  ``.proj_solid_angle``), ``.check()`` (the dict ``cfsrad check --json`` prints),
  ``.rebin(basis)``;
- ``mkillum(octree, rad, options=[...]) -> str``: the drop-in mkillum (with ``d=file.xml``);
- ``Model.load(path)``: your building (a cfsrad.toml or a honeybee folder), ``.check()``,
  ``.run(sky=...)``: one moment (as ``cfsrad run --model``), a ``Moment`` with lux per grid
  and a picture per view as numpy arrays; ``.annual(weather)``: a year (as ``cfsrad annual
  --model``), an ``Annual`` with ``.hourly(method, grid)`` (hours x sensors), ``.metrics``;
- ``reference.direct(...)``: the exact direct light of a window in a black room;
- ``synth(kind, out)``: synthetic IEA 21 data sets with known answers;
- ``Error``: what every failure raises, with the command line's ``file:line: what`` message.

Long calls can be interrupted with Ctrl-C (KeyboardInterrupt): the engine's programs are
stopped and nothing partial is written. The Radiance engine is found or installed as the
command line does it (``engine_path()``).
"""

from ._cfsrad import Annual, Basis, Bsdf, Error, Model, Moment, convert, engine_path, engine_program, mkillum, synth
from . import reference

__all__ = ["Annual", "Basis", "Bsdf", "Error", "Model", "Moment", "convert", "engine_path", "engine_program", "mkillum", "reference", "synth"]
__version__ = "0.1.0"
