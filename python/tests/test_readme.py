"""The README's "From Python" example runs as written and prints what its comments say."""

from __future__ import annotations

import contextlib
import io
import re

import tankdyn as td


def readme_example(root) -> str:
    text = (root / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## From Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 1, "the From Python section has one python example"
    return blocks[0]


def test_readme_from_python_example_runs(root):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(readme_example(root), "README.md (From Python)", "exec"), {})
    lines = out.getvalue().splitlines()
    assert lines[0] == "rad"
    # The gunner's 10 mrad/s for the last second raises the gun by about 10 mrad.
    m = re.fullmatch(r"gun raised (\S+) mrad", lines[1])
    assert m and 8.0 < float(m[1]) < 12.0, lines[1]
    assert lines[2].startswith("PSD peak at ")
    assert lines[3] == "speed.kmh must be >= 0 (got -5)"
    assert len(lines) == 4
