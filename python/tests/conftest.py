"""Shared fixtures: the default robot, and the `endo` tool of the same build for comparisons."""

import json
import os
import subprocess

import pytest

import endo

try:  # the build tree's paths; an installed module has none (then $ENDO_CLI, $ENDO_TWIN)
    from endo import _build_paths
except ImportError:
    _build_paths = None


@pytest.fixture(scope="session")
def robot():
    return endo.Robot.load()


@pytest.fixture(scope="session")
def cli():
    """Runs build/endo with arguments; returns (exit code, stdout, stderr)."""
    path = os.environ.get("ENDO_CLI") or (_build_paths.ENDO_CLI if _build_paths else "")
    if not path or not os.access(path, os.X_OK):
        pytest.skip(f"the endo tool is not built ({path})")

    def run(*args):
        p = subprocess.run([path, *map(str, args)], capture_output=True, text=True, timeout=120)
        return p.returncode, p.stdout, p.stderr

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """Runs the endo tool with --json and returns the parsed output (exit code must be 0)."""

    def run(*args):
        code, out, err = cli(*args, "--json")
        assert code == 0, err
        return json.loads(out)

    return run


@pytest.fixture
def twin():
    """endo-twin with the SerialControl firmware behind a pty (skipped when not built)."""
    try:
        endo.find_twin()
    except FileNotFoundError as e:
        pytest.skip(str(e))
    with endo.Twin() as t:
        yield t
