"""Run the CLI in a subprocess, as a user does, and check the one-line error contract."""

from __future__ import annotations

import os
import subprocess
import sys

from tests.paths import REPO


def run_cli(*args, cwd=None, timeout=120, env=None) -> subprocess.CompletedProcess:
    full_env = {**os.environ, "PYTHONPATH": str(REPO), **(env or {})}
    full_env.pop("SHADELAB_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "app", *map(str, args)], cwd=cwd or REPO,
                          capture_output=True, text=True, timeout=timeout, env=full_env)


def assert_clean_error(result: subprocess.CompletedProcess, *fragments: str) -> str:
    """Exit status 2, exactly one stderr line `shadelab: error: ...` containing the fragments,
    and no traceback."""
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, (result.returncode, result.stderr)
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("shadelab: error: "), lines[0]
    assert "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


def modules_loaded_by(code: str, cwd=None) -> set[str]:
    """Run `code` in a fresh interpreter; the names in sys.modules afterwards (an import
    hygiene check: what a path really pulls in, not what it claims to)."""
    probe = code + "\nimport sys\nprint('\\n'.join(sorted(sys.modules)))\n"
    result = subprocess.run([sys.executable, "-c", probe], cwd=cwd or REPO, capture_output=True,
                            text=True, timeout=120,
                            env={**os.environ, "PYTHONPATH": str(REPO)})
    assert result.returncode == 0, result.stderr
    return set(result.stdout.split())


def loaded_from(modules: set[str], *packages: str) -> list[str]:
    """The modules that are one of `packages` or inside one."""
    return sorted(m for m in modules if any(m == p or m.startswith(p + ".") for p in packages))
