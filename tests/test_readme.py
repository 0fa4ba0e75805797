"""The README's two set-up commands stay true: CI runs exactly the documented test command
and the main-job command runs the shipped L-35 case."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _bash_blocks(text: str) -> list[str]:
    return [b.strip() for b in re.findall(r"```bash\n(.*?)```", text, re.S)]


def test_ci_runs_the_readme_test_command_verbatim():
    blocks = _bash_blocks((ROOT / "README.md").read_text())
    test_cmd = next(b for b in blocks if "pytest" in b)
    assert test_cmd in (ROOT / ".ci" / "run").read_text()


def test_readme_main_job_runs_the_l35_case():
    blocks = _bash_blocks((ROOT / "README.md").read_text())
    main_cmd = next(b for b in blocks if "jerkfem run" in b)
    assert main_cmd.endswith("jerkfem run cases/l35.yaml")
    assert (ROOT / "cases" / "l35.yaml").is_file()
