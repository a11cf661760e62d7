"""The README's "From Python" example runs as written (after the README's first command,
whose results folder it reads)."""

from __future__ import annotations

import contextlib
import io
import os
import re

import tankdyn as td


def readme_example(root) -> str:
    text = (root / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## From Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 1, "the From Python section has one python example"
    return blocks[0]


def test_readme_from_python_example_runs(root, run_cli, tmp_path):
    # `cargo run --release -- run` writes results/t72_class_d_20kmh/ below the working folder.
    run_cli("run", cwd=tmp_path)
    assert (tmp_path / "results" / "t72_class_d_20kmh" / "summary.json").is_file()
    out = io.StringIO()
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(readme_example(root), "README.md (From Python)", "exec"), {})
    finally:
        os.chdir(cwd)
    lines = out.getvalue().splitlines()
    # Three modes, the unit, the spectral peak, the comfort figure, then the input error.
    assert [l.split()[0] for l in lines[:3]] == [m.dominant for m in td.modes("t72", {"hull.mass": 25000})]
    assert lines[3] == "m/s^2"
    assert lines[4].startswith("PSD peak at ") and lines[5].startswith("Wk-weighted RMS ")
    assert lines[6] == "speed.kmh must be >= 0 (got -5)"
