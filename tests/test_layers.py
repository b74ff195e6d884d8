"""The layers of the house, checked by a maintained tool: import-linter runs the contracts of pyproject.toml
(``[tool.importlinter]``: saa_core pure, world knows no encounter, encounter knows no study, only the command line
imports reports, reports fly nothing, study.mc without a cycle). And no function over 60 lines."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import jsbsim

from study.identity import code_identity

ROOT = Path(__file__).resolve().parents[1]
CONTRACTS = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"]
MAX_FUNCTION_LINES = 60  # issue 24: no function of saa_core, study or reports over 60 lines


def lint_imports(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """``lint-imports`` in a child process (it builds its own import graph from the source files)."""
    command = "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"
    env = {**os.environ, "PYTHONPATH": str(cwd)}
    return subprocess.run(
        [sys.executable, "-c", command, *args, "--no-cache", "--no-logo"],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
    )


def test_every_import_contract_is_kept():
    run = lint_imports()
    assert run.returncode == 0, run.stdout + run.stderr
    assert f"Contracts: {len(CONTRACTS)} kept, 0 broken." in run.stdout, run.stdout


def test_a_forbidden_import_breaks_its_contract(tmp_path):
    """The linter is not vacuous: the same contracts on a copy of saa_core that imports study are broken."""
    for package in ("saa_core", "study", "reports"):
        (tmp_path / package).mkdir()
        (tmp_path / package / "__init__.py").write_text("")
    (tmp_path / "saa_core" / "leak.py").write_text("import study\n")
    config = tmp_path / "contracts.toml"
    config.write_text(
        '[tool.importlinter]\nroot_packages = ["saa_core", "study", "reports"]\n'
        '[[tool.importlinter.contracts]]\nname = "core pure"\ntype = "forbidden"\n'
        'source_modules = ["saa_core"]\nforbidden_modules = ["study", "reports"]\n'
    )
    run = lint_imports(str(config), cwd=tmp_path)
    assert run.returncode == 1 and "saa_core.leak -> study" in run.stdout, run.stdout + run.stderr


def test_the_reports_contract_covers_every_module_of_study_but_the_command_line():
    contract = next(c for c in CONTRACTS if c["id"] == "only-cli-imports-reports")
    modules = {
        f"study.{p.stem if p.is_file() else p.name}"
        for p in (ROOT / "study").iterdir()
        if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").is_file()
    }
    assert modules - {"study.cli"} == set(contract["source_modules"]) - {"saa_core"}


def test_the_code_identity_names_the_jsbsim_that_flies():
    """``study.identity`` reads JSBSim's version from its distribution (so that reading a store imports no JSBSim):
    the same string as the module's own."""
    assert metadata.version("jsbsim") == jsbsim.__version__
    assert f" jsbsim {jsbsim.__version__} " in code_identity()


def long_functions(base: Path = ROOT, roots=("saa_core", "study", "reports")) -> list[tuple[str, str, int]]:
    """``(path:line, name, lines)`` of every function or method longer than ``MAX_FUNCTION_LINES`` (from its def
    line to its last line, the docstring included)."""
    out = []
    for root in roots:
        for path in sorted((base / root).rglob("*.py")):
            tree = ast.parse(path.read_text(), filename=str(path))
            for node in ast.walk(tree):
                if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    n = node.end_lineno - node.lineno + 1
                    if n > MAX_FUNCTION_LINES:
                        out.append((f"{path.relative_to(base).as_posix()}:{node.lineno}", node.name, n))
    return out


def test_no_function_is_over_60_lines():
    offenders = long_functions()
    text = "\n".join(f"{where}:{name}:{n}" for where, name, n in offenders)
    assert not offenders, f"functions over {MAX_FUNCTION_LINES} lines:\n{text}"


def test_the_length_check_counts_lines_as_written(tmp_path):
    """A 61-line function is found, a 60-line one is not (a hand-counted pair: def line, 59 lines, return)."""
    body = "\n".join(f"    x{k} = {k}" for k in range(59))
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "m.py").write_text(f"def ok():\n{body}\n\n\ndef long():\n{body}\n    return x0\n")
    assert long_functions(tmp_path, ("pkg",)) == [("pkg/m.py:63", "long", 61)]
