"""Refresh ``requirements.lock`` and re-verify, in the same step, what the lock decides.

``python tools/refresh_lock.py`` (from the repository root, with the dev extra installed, which
brings ``uv``):

1. resolves the newest releases that pyproject.toml's ranges allow (every runtime, dev and bench
   dependency, with their hashes) into ``requirements.lock``;
2. installs exactly that lock into a fresh virtual environment (``--require-hashes``) with the
   package on top, as ``.ci/run`` and the README do;
3. runs the golden record (tests/test_golden.py) there: a lock that changes a result fails here;
4. runs the full reproduction there and writes its experiments table into README.md's results
   table, then prints ``git diff --stat``: a refresh changes the printed digits or nothing.

``--no-upgrade`` keeps the locked versions (re-verifies the current lock); ``--skip-reproduce``
stops after the golden record. The old lock is restored if a step fails.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LOCK = ROOT / "requirements.lock"
README = ROOT / "README.md"
# the extras the lock holds: everything CI installs (the README's commands install the same)
EXTRAS = ["dev", "bench", "docs", "notebooks", "explore", "cfd"]
COMPILE = ["uv", "pip", "compile", "pyproject.toml",
           *(arg for extra in EXTRAS for arg in ("--extra", extra)),
           "--generate-hashes", "--universal", "--python-version", "3.11",
           "-o", "requirements.lock"]  # fmt: skip


def run(*cmd: str | Path, cwd: Path = ROOT) -> None:
    print("+", " ".join(map(str, cmd)), flush=True)
    subprocess.run(list(map(str, cmd)), cwd=cwd, check=True)


def readme_with_table(readme: str, report: str) -> str:
    """README text with its results table replaced by the report's experiments table."""
    lines = report.splitlines()
    start = lines.index("## Experiments")
    first = next(i for i in range(start, len(lines)) if lines[i].startswith("| experiment |"))
    last = next(i for i in range(first, len(lines)) if not lines[i].startswith("|"))
    table = lines[first:last]
    old = readme.splitlines()
    begin = next(i for i, line in enumerate(old) if line.startswith("| experiment |"))
    end = next(i for i in range(begin, len(old)) if not old[i].startswith("|"))
    return "\n".join([*old[:begin], *table, *old[end:]]) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-upgrade", action="store_true", help="keep the locked versions")
    ap.add_argument("--skip-reproduce", action="store_true", help="stop after the golden record")
    args = ap.parse_args()
    backup = LOCK.read_text()
    try:
        run(*COMPILE, *([] if args.no_upgrade else ["--upgrade"]))
        with tempfile.TemporaryDirectory(prefix="anguilliform-lock-") as tmp:
            venv = Path(tmp) / "venv"
            run(sys.executable, "-m", "venv", venv)
            py = venv / "bin" / "python"
            run(py, "-m", "pip", "install", "-q", "--require-hashes", "-r", LOCK)
            run(py, "-m", "pip", "install", "-q", "--no-deps", "-e", ROOT)
            run(py, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests/test_golden.py")
            if not args.skip_reproduce:
                out = Path(tmp) / "reproduction"
                run(venv / "bin" / "anguilliform", "reproduce", "-o", out)
                report = (out / "report.md").read_text()
                README.write_text(readme_with_table(README.read_text(), report))
                for fig in ("control_waves.png", "phase_lags.png"):
                    shutil.copy(out / "figures" / fig, ROOT / "docs" / "figures" / fig)
    except (subprocess.CalledProcessError, OSError, StopIteration, ValueError) as exc:
        LOCK.write_text(backup)
        print(f"refresh failed, requirements.lock restored: {exc}", file=sys.stderr)
        return 1
    run("git", "diff", "--stat", "--", "requirements.lock", "README.md", "docs/figures")
    return 0


if __name__ == "__main__":
    sys.exit(main())
