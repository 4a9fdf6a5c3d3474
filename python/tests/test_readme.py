"""The README's Python example is python/examples/quickstart.py, verbatim, and it runs
and prints what the README says."""

import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]


def readme_block():
    text = (ROOT / "README.md").read_text()
    m = re.search(r"<!-- python quickstart -->\s*```python\n(.*?)```", text, re.S)
    assert m, "README.md: no ```python block after <!-- python quickstart -->"
    return m.group(1)


def test_readme_example_is_the_quickstart_file_and_runs():
    code = (ROOT / "python/examples/quickstart.py").read_text()
    assert readme_block() == code
    out = subprocess.run([sys.executable, str(ROOT / "python/examples/quickstart.py")],
                         check=True, capture_output=True, text=True, timeout=600).stdout
    assert 'Design(n=2, N=198, status="converged", T0 rows=128) True' in out
    assert "(88, array([-6.]), 'qp')" in out
