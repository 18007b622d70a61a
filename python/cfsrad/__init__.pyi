"""Type stubs of the cfsrad package (the native module is cfsrad._cfsrad)."""

import os
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

from . import reference as reference

PathLike = Union[str, os.PathLike[str]]
__version__: str

class Error(Exception):
    """Every failure of a cfsrad call; the message is the command line's (`file:line: what`)."""

class Basis:
    """An angle basis: patch centres (BSDF frame) and projected solid angles."""

    def __init__(self, name: str) -> None:
        """kf, kh, kq, tregenza, 5deg, or a full name such as "LBNL/Klems Full"."""
    @property
    def name(self) -> str: ...
    @property
    def directions(self) -> npt.NDArray[np.float64]:
        """(n, 3): each patch's centre direction, unit vectors in the BSDF frame (z > 0)."""
    @property
    def angles(self) -> npt.NDArray[np.float64]:
        """(n, 2): each patch's centre (theta, phi) in degrees."""
    @property
    def proj_solid_angle(self) -> npt.NDArray[np.float64]:
        """(n,): each patch's projected solid angle in sr (they add up to pi)."""
    @property
    def definition(self) -> list[tuple[float, int]]: ...
    def patch_of(self, direction: Sequence[float]) -> Optional[int]: ...
    def __len__(self) -> int: ...

class Bsdf:
    """A BSDF file (matrix, or tensor tree). matrix()[o, i]: outgoing patch o, incident patch i."""

    @staticmethod
    def load(path: PathLike) -> Bsdf: ...
    @staticmethod
    def from_matrix(matrix: npt.ArrayLike, basis_in: str, basis_out: Optional[str] = None, name: str = "matrix") -> Bsdf:
        """A transmission-front BSDF from an array (outgoing patches, incident patches) in 1/sr."""
    def save(self, path: PathLike, legacy: bool = False) -> None: ...
    def matrix(self, block: str = "tf", wavelength: str = "visible") -> npt.NDArray[np.float64]:
        """Shape (len(basis_out), len(basis_in)); values are BTDF in 1/sr."""
    @property
    def basis_in(self) -> Basis: ...
    @property
    def basis_out(self) -> Basis: ...
    @property
    def blocks(self) -> list[tuple[str, str]]: ...
    @property
    def material(self) -> dict[str, Any]: ...
    @property
    def report(self) -> Optional[dict[str, Any]]: ...
    @property
    def notes(self) -> list[str]: ...
    @property
    def is_tree(self) -> bool: ...
    def check(self, tolerance: float = 1e-3, clamp_negative: bool = False) -> dict[str, Any]:
        """The dict `cfsrad check FILE --json` prints."""
    def rebin(self, basis: str, rows: Optional[str] = None) -> Bsdf: ...

class Moment:
    """One moment's results (what `Model.run` returns).

    illuminance[grid]: (sensors,) lux; sensors[grid]: (sensors, 6); pictures[view]:
    (height, width, 3) float32 radiance in W/(sr m2), row 0 at the top. With `out=`, the
    paths of the files `cfsrad run --out` writes.
    """

    @property
    def illuminance(self) -> dict[str, npt.NDArray[np.float64]]:
        """grid name -> (sensors,) lux, in the grid's order."""
    @property
    def sensors(self) -> dict[str, npt.NDArray[np.float64]]:
        """grid name -> (sensors, 6): x y z dx dy dz in model units."""
    @property
    def pictures(self) -> dict[str, npt.NDArray[np.float32]]:
        """view name -> (height, width, 3) radiance, W/(sr m2), row 0 at the top."""
    @property
    def hdr(self) -> dict[str, str]:
        """view name -> its Radiance HDR file (empty without `out=`)."""
    @property
    def png(self) -> dict[str, str]:
        """view name -> its tone-mapped PNG (empty without `out=`)."""
    @property
    def luminance_png(self) -> dict[str, str]:
        """view name -> its false-colour luminance PNG (empty without `out=`)."""
    @property
    def csv(self) -> dict[str, str]:
        """grid name -> its CSV x,y,z,dx,dy,dz,lux (empty without `out=`)."""
    @property
    def results(self) -> dict[str, Any]:
        """What results.json holds: sky, settings, windows, grids (mean/min/max), warnings, times."""
    @property
    def out(self) -> Optional[str]:
        """The output directory, None when `out=` was not given."""
    @property
    def method(self) -> str:
        """The method run: "mkillum" or "bsdf"."""
    @property
    def warnings(self) -> list[str]: ...

class Annual:
    """A year's results (what `Model.annual` returns): hourly lux per method and grid as
    numpy arrays of shape (hours, sensors), the metrics and files of `cfsrad annual`."""

    def hourly(self, method: str, grid: str) -> npt.NDArray[np.float64]:
        """(hours, sensors), lux: row h is the weather's hour h (`hours[h]`), column s the
        grid's sensor s (`sensors(grid)[s]`); the values of `<method>/<grid>.csv`."""
    def sensors(self, grid: str) -> npt.NDArray[np.float64]:
        """(sensors, 6): x y z dx dy dz, as the year used them (`sensors/<grid>.pts`)."""
    @property
    def hours(self) -> npt.NDArray[np.uint32]:
        """(hours, 3): month, day, the file's hour label (1..24)."""
    @property
    def methods(self) -> list[str]:
        """"cfsrad", "three-phase", "five-phase"."""
    @property
    def grids(self) -> list[str]: ...
    @property
    def metrics(self) -> dict[str, Any]:
        """annual.json's "methods": DA_mean, sDA, UDI_mean, ASE, ... per method (and per grid
        under "grids")."""
    @property
    def results(self) -> dict[str, Any]:
        """All of annual.json."""
    @property
    def report(self) -> Optional[str]:
        """The path of report.html; None when `out=` was not given."""
    @property
    def out(self) -> Optional[str]:
        """The output directory, None when `out=` was not given."""

class Model:
    """Your building: Radiance files, windows (plain or CFS), grids, views, site."""

    @staticmethod
    def load(path: PathLike) -> Model: ...
    def check(self) -> dict[str, Any]: ...
    def run(
        self,
        sky: Union[PathLike, str, None] = None,
        weather: Optional[PathLike] = None,
        at: Optional[str] = None,
        method: str = "mkillum",
        out: Optional[PathLike] = None,
        quick: bool = False,
        variants: Optional[Mapping[str, PathLike]] = None,
        progress: Union[bool, Callable[[str], Any], None] = None,
        *,
        ab: int = ...,
        ad: int = ...,
    ) -> Moment:
        """One moment, as `cfsrad run --model`: sky= a file or Radiance text, or weather= with
        at="M/D/H"; method "mkillum", "bsdf" or "auto"; out= a directory for the files (None:
        none kept); progress=True prints each step to stderr, a callable gets each step;
        ab=, ad= as `cfsrad run --ab --ad`."""
    def annual(
        self,
        weather: PathLike,
        quick: bool = False,
        out: Optional[PathLike] = None,
        variants: Optional[Mapping[str, Union[PathLike, Sequence[PathLike]]]] = None,
        progress: Union[bool, Callable[[str], Any], None] = None,
        *,
        sunny_checks: int = ...,
        overcast_checks: int = ...,
        ab: int = ...,
        v_ab: int = ...,
        ad: int = ...,
        truth_ab: int = ...,
        sensor_block: int = ...,
    ) -> Annual:
        """A year, as `cfsrad annual --model M --weather W`: weather= an EPW, WEA or TMY3 CSV
        file or "tmy3[:ID]"; quick as --quick; out= a directory for the files (None: none
        kept); the keywords are the command line's --sunny-checks, --ab, ... options."""
    @property
    def name(self) -> str: ...
    @property
    def path(self) -> str: ...
    @property
    def units(self) -> Optional[str]: ...
    @property
    def windows(self) -> list[dict[str, Any]]: ...
    @property
    def grids(self) -> list[str]: ...
    @property
    def views(self) -> list[str]: ...
    @property
    def site(self) -> dict[str, Any]: ...
    @property
    def warnings(self) -> list[str]: ...
    def sensors(self, grid: str) -> npt.NDArray[np.float64]:
        """(n, 6): x y z dx dy dz in model units."""

def convert(
    paths: Sequence[PathLike], basis: str = "epfl", clamp_negative: bool = False, material: Optional[str] = None
) -> Bsdf:
    """IEA 21 files -> BSDF matrix; basis: "epfl" (145 x 1297), "tregenza", "klems-full"."""

def mkillum(octree: PathLike, rad: Union[PathLike, str, Sequence[PathLike]], options: Sequence[str] = ...) -> str:
    """The drop-in mkillum; returns the scene text it writes to standard output."""

def synth(kind: str, out: PathLike, tau: Optional[float] = None, sigma: Optional[float] = None, sym: int = 0) -> list[str]:
    """A synthetic IEA 21 data set (lambert, clear, redirect, lumitop) written into `out`."""

def engine_path() -> str:
    """The Radiance engine's directory, found or installed as `cfsrad engine path` does."""

def engine_program(name: str) -> tuple[str, str]:
    """(path of the engine's program `name`, the RAYPATH cfsrad runs it with)."""
