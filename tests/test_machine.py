"""app/machine.py: what benchmark reports say about the machine."""

from __future__ import annotations

import os

from app.machine import cpu_name, usable_cores


def test_the_machine_description_names_a_cpu_and_usable_cores():
    assert cpu_name().strip()
    assert 1 <= usable_cores() <= (os.cpu_count() or 1)
