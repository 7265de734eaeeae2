"""read_either_way: a PLY or STL test run twice, its files read as bytes and then through a
mapping (app/inputs.py input_view maps only big files: here every file)."""

from __future__ import annotations

import pytest

from tests.mappings import recorded_mappings


@pytest.fixture(params=["read", "mapped"])
def read_either_way(request, monkeypatch):
    import app.meshes.files as files

    mapped = request.param == "mapped"
    made = recorded_mappings(monkeypatch, 1 if mapped else 1 << 62)
    views = []  # each PLY or STL file read (read_mesh_file opens it with input_view)
    real_view = files.input_view

    def counted(*args, **kwargs):
        views.append(args[0])
        return real_view(*args, **kwargs)

    monkeypatch.setattr(files, "input_view", counted)
    yield
    if mapped:  # every PLY and STL file the test read was mapped (a lease is granted here)
        assert len(made) == len(views) and None not in made, (made, views)
    else:
        assert not made
