from typing import Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

from . import Bsdf

def direct(
    window: npt.ArrayLike,
    sensors: npt.ArrayLike,
    *,
    up: Sequence[float] = (0.0, 0.0, 1.0),
    bsdf: Optional[Bsdf] = None,
    lambertian: Optional[float] = None,
    glass: Optional[float] = None,
    sky: Union[str, float, None] = None,
    spread: str = "column",
) -> npt.NDArray[np.float64]:
    """Direct irradiance (W/m2) of one window at each sensor of a black room, exactly; shape (n,)."""
