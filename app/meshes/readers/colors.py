"""Per-vertex colours from a file, brought to [0, 1] (docs/mesh-readers.md#vertex-colours).

Integer colours are divided by their type's maximum (255 for uchar, 65535 for ushort). Real
colours are taken as they are when every one lies in [0, 1]; when some exceed 1 and none
exceeds 255, the file wrote 0..255 and all are divided by 255 (with a warning). A vertex whose
colour is missing, not finite or out of range has none: it takes its part's diffuse colour
when the part is assembled (`filled`).
"""

from __future__ import annotations

import numpy as np

INTEGER_MAXIMUM = {"u1": 255.0, "u2": 65535.0, "u4": 4294967295.0, "i1": 127.0, "i2": 32767.0,
                   "i4": 2147483647.0}


def normalised(values: np.ndarray, where: str, integer_type: str | None = None):
    """(V, 3) colours with NaN rows where a vertex has none, and the warnings to report."""
    colors = np.asarray(values, dtype=np.float64)
    warnings = []
    if integer_type is not None:
        colors = colors / INTEGER_MAXIMUM[integer_type]
    with np.errstate(invalid="ignore"):
        finite = np.isfinite(colors).all(axis=1)
        largest = colors[finite].max(initial=0.0)
        if integer_type is None and 1.0 < largest <= 255.0:
            colors = colors / 255.0
            warnings.append(f"{where} go up to {largest:g}: read as 0..255")
        valid = finite & (colors >= 0.0).all(axis=1) & (colors <= 1.0).all(axis=1)
    if not valid.all():
        bad = int((~valid).sum())
        warnings.append(f"{bad} of {len(colors)} {where} are not finite or outside the range: "
                        "those vertices take their part's diffuse colour")
        colors[~valid] = np.nan
    return colors, warnings


def filled(colors: np.ndarray | None, diffuse) -> np.ndarray | None:
    """A part's per-vertex colours with every missing one replaced by its diffuse colour."""
    if colors is None:
        return None
    missing = np.isnan(colors).any(axis=1)
    if missing.all():
        return None
    if missing.any():
        colors = colors.copy()
        colors[missing] = diffuse
    return colors
