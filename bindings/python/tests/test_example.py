"""examples/python/hmm_quickstart.py runs, and prints what docs/python.md shows."""

import os
import re
import subprocess
import sys

from conftest import REPO


def test_quickstart_prints_the_documented_output():
    script = REPO / "examples" / "python" / "hmm_quickstart.py"
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         env=dict(os.environ), timeout=60, check=False)
    assert run.returncode == 0, run.stderr
    page = (REPO / "docs" / "python.md").read_text()
    m = re.search(r"<!-- hmm_quickstart output -->\n```\n(.*?)```\n", page, re.S)
    assert m, "docs/python.md: no output block after <!-- hmm_quickstart output -->"
    assert run.stdout == m.group(1)
