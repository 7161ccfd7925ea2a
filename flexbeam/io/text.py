"""How numbers are written for a person: an angle is radians (the unit of the data, files and
signals) with degrees in parentheses."""
from __future__ import annotations

import math


def angle_text(value_rad: float) -> str:
    """An angle as the command line and the result summaries print it.

    Parameters
    ----------
    value_rad : float

    Returns
    -------
    str
        E.g. ``"0.0920441 rad (5.2737 deg)"``.
    """
    return f"{value_rad:.6g} rad ({math.degrees(value_rad):.4f} deg)"
