"""docs/api.md's examples run as written: every ```python block, in order, in one namespace (a few seconds of
kinematic flight and one three-encounter study)."""

import re
from pathlib import Path

DOC = Path(__file__).resolve().parents[1] / "docs" / "api.md"


def blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)


def test_every_python_block_of_the_api_page_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # the examples run from any folder
    monkeypatch.setattr("sys.path", list(__import__("sys").path))  # the last block extends sys.path
    code = blocks()
    assert len(code) == 6
    namespace = {"__name__": "__api_doc__"}
    for k, block in enumerate(code):
        exec(compile(block, f"{DOC.name} block {k + 1}", "exec"), namespace)
    out = capsys.readouterr().out
    assert "is not allowed" in out  # the two refused inputs printed their one-line errors
    assert out.count("turn_rate_rad_s = 5.0 is not allowed") == 1
