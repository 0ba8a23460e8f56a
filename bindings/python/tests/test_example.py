"""The scripts of examples/python/ run, and print what docs/python.md shows."""

import os
import re
import subprocess
import sys

import pytest

from conftest import REPO

EXAMPLES = ["hmm_quickstart", "pbd_quickstart", "recognition_quickstart"]


def test_every_example_is_tested():
    assert sorted(p.stem for p in (REPO / "examples" / "python").glob("*.py")) == sorted(EXAMPLES)


@pytest.mark.parametrize("name", EXAMPLES)
def test_example_prints_the_documented_output(name):
    script = REPO / "examples" / "python" / f"{name}.py"
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         env=dict(os.environ), timeout=60, check=False)
    assert run.returncode == 0, run.stderr
    page = (REPO / "docs" / "python.md").read_text()
    m = re.search(rf"<!-- {name} output -->\n```\n(.*?)```\n", page, re.S)
    assert m, f"docs/python.md: no output block after <!-- {name} output -->"
    assert run.stdout == m.group(1)
