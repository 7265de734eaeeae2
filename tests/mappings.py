"""Which files app/inputs.py input_view maps: a record of every lease-and-map attempt."""

from __future__ import annotations

import app.inputs as inputs


def recorded_mappings(monkeypatch, min_bytes: int | None = None) -> list:
    """From now on (`min_bytes`: the mapping threshold, where given), each attempt to map a
    file appends its mapping, or None where no lease or mapping was had."""
    if min_bytes is not None:
        monkeypatch.setattr(inputs, "MAP_MIN_BYTES", min_bytes)
    made = []
    real = inputs.leased_mapping

    def recorded(fd, size):
        mapping = real(fd, size)
        made.append(mapping)
        return mapping

    monkeypatch.setattr(inputs, "leased_mapping", recorded)
    return made
