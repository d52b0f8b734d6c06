"""Every `python` code block of docs/python.md runs as written, from the repository's root."""
import os
import re
import subprocess
import sys

import pytest

from conftest import ROOT

DOC = ROOT / "docs" / "python.md"
BLOCKS = re.findall(r"^```python\n(.*?)^```", DOC.read_text(), flags=re.M | re.S)


def test_the_page_has_python_blocks():
    assert BLOCKS, "no ```python block found in docs/python.md"


@pytest.mark.parametrize("code", BLOCKS, ids=[f"block{i + 1}" for i in range(len(BLOCKS))])
def test_block_runs(code):
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, env=dict(os.environ))
    assert p.returncode == 0, f"docs/python.md block failed:\n{code}\n--- stderr:\n{p.stderr}"
