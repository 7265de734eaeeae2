"""read_either_way: a PLY or STL test run twice, its files read as bytes and then through a
mapping (app/inputs.py input_view maps only big files: here every file)."""

from __future__ import annotations

import pytest


@pytest.fixture(params=["read", "mapped"])
def read_either_way(request, monkeypatch):
    import app.inputs as inputs

    mapped = request.param == "mapped"
    monkeypatch.setattr(inputs, "MAP_MIN_BYTES", 1 if mapped else 1 << 62)
    made = []
    real = inputs.leased_mapping

    def recorded(fd, size):
        mapping = real(fd, size)
        made.append(mapping is not None)
        return mapping

    monkeypatch.setattr(inputs, "leased_mapping", recorded)
    yield
    if not mapped:
        assert not made
        return
    assert all(made), made  # every PLY and STL file was mapped (a lease is granted here)
    kind = getattr(request.node, "callspec", None) and request.node.callspec.params.get("kind")
    assert made or kind in ("obj", "off"), "no file was mapped"
