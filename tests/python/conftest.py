"""Shared fixtures: the qlasim program (QLASIM_EXE, set by ctest) and the repo's example files."""
import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "qasm"


@pytest.fixture(scope="session")
def cli():
    exe = os.environ.get("QLASIM_EXE")
    if not exe:
        pytest.skip("QLASIM_EXE is not set (ctest sets it to the built qlasim program)")

    def run(*args, json_out=True, check=True):
        p = subprocess.run([exe, *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"qlasim {' '.join(map(str, args))} exited {p.returncode}: {p.stderr}")
        return json.loads(p.stdout) if json_out and p.returncode == 0 else p

    return run
