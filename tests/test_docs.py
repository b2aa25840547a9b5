"""The API reference builds from the docstrings with Sphinx, warnings as errors, and
lists every public name."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import explicable

SOURCE = Path(__file__).resolve().parents[1] / "docs" / "reference"


def test_the_reference_builds_without_warnings_and_lists_every_public_name(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q",
                           "-b", "html", "-d", str(tmp_path / "doctrees"), str(SOURCE),
                           str(tmp_path / "html")], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    html = (tmp_path / "html" / "api.html").read_text(encoding="utf-8")
    ids = set(re.findall(r'id="(explicable\.[\w.]+)"', html))
    missing = [n for n in explicable.__all__
               if f"explicable.{n}" not in ids and f"explicable.api.{n}" not in ids]
    assert not missing, f"not in the reference: {missing}"
    # the docstrings' roles became links (a broken role would show as text)
    assert 'href="#explicable.load_problem"' in html
