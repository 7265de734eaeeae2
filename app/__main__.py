"""``python -m app`` is the same as the ``shadelab`` command."""

from app.cli import run

run()
