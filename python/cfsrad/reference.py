"""Exact answers, computed without the renderer, to judge what a renderer gives.

``direct(window, sensors, ...)``: the irradiance one window sends straight to each sensor of
an otherwise black room (``cfsrad::reference::direct``, see the project's docs/reference.md).
"""

import numpy as np

from ._cfsrad import reference_direct as _direct


def direct(window, sensors, *, up=(0.0, 0.0, 1.0), bsdf=None, lambertian=None, glass=None, sky=None, spread="column"):
    """The direct irradiance (W/m2; x 179 lm/W for illuminance) a window sends to sensors.

    window: the polygon's vertices, (k, 3), ordered so that the right-hand normal points
        into the room.
    sensors: (n, 6) or (6,): x y z dx dy dz per sensor, as rtrace reads them.
    up: the BSDF up vector (mkillum's u=; world +Z by default).
    The window is one of:
        bsdf=Bsdf: its transmission front matrix under ``sky``;
        lambertian=L: a constant radiance L (W/sr/m2) in every direction;
        glass=tn: Radiance glass of transmissivity tn under ``sky``.
    sky: the text gensky or gendaylit prints (its sun included), or a number (a uniform sky
        of that radiance, no sun).
    spread: "column" (the sun in its own column, mkillum's default) or "interpolated"
        (mkillum's x=i).

    Returns a numpy array of shape (n,).
    """
    w = np.ascontiguousarray(window, dtype=float)
    s = np.ascontiguousarray(np.atleast_2d(np.asarray(sensors, dtype=float)))
    return _direct(w, s, up=list(map(float, up)), bsdf=bsdf, lambertian=lambertian, glass=glass, sky=sky, spread=spread)


__all__ = ["direct"]
