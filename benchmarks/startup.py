"""CPU time of the command line's start-up:
`python benchmarks/startup.py [--rounds 7] [--tree DIR ...] [--json F]`.

Each case is a fresh interpreter (``python -m anguilliform ...``, what the ``anguilliform``
script runs) timed by its CPU time (user + system, from ``os.wait4``), not wall time, because the
machine may be shared. The cases run interleaved, round after round, so that a change of load hits
every case alike; the median over rounds is printed, with three references: a bare interpreter,
``import typer`` and a one-command typer application's ``run --help`` (the floor of any typer
command line with rich help). ``--tree DIR`` (repeatable) runs the anguilliform cases with
``DIR/src`` first on the path, every tree in the same rounds: ``--tree . --tree /work/main``
compares this checkout with another, interleaved.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

#: A one-command typer application with an option, declared as ours are.
MINIMAL_APP = '''
from pathlib import Path
from typing import Annotated
import typer
app = typer.Typer()
@app.callback()
def main() -> None:
    """A group."""
@app.command()
def run(name: Annotated[str, typer.Argument(help="a name")],
        output: Annotated[Path | None, typer.Option("-o", help="a file")] = None) -> None:
    """A command."""
app(["run", "--help"])
'''

REFERENCES: dict[str, list[str]] = {
    "python -c pass": ["-c", "pass"],
    "python -c 'import typer'": ["-c", "import typer"],
    "minimal typer app: run --help": ["-c", MINIMAL_APP],
}
CASES: dict[str, list[str]] = {
    "anguilliform --version": ["-m", "anguilliform", "--version"],
    "anguilliform --help": ["-m", "anguilliform", "--help"],
    "anguilliform run --help": ["-m", "anguilliform", "run", "--help"],
    "anguilliform animate --help": ["-m", "anguilliform", "animate", "--help"],
    "anguilliform muscle sine --help": ["-m", "anguilliform", "muscle", "sine", "--help"],
}


def cpu_seconds(args: list[str], tree: str | None = None) -> float:
    """User + system CPU time (s) of ``python args`` in a child process, its output discarded;
    with ``tree``, its ``src`` first on the path."""
    env = dict(os.environ)
    if tree is not None:
        env["PYTHONPATH"] = os.path.join(os.path.abspath(tree), "src")
    proc = subprocess.Popen(
        [sys.executable, *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env
    )
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"python {' '.join(args)} exited with {proc.returncode}")
    return usage.ru_utime + usage.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7, help="interleaved rounds (default 7)")
    ap.add_argument("--tree", action="append", help="a source tree to time (repeatable)")
    ap.add_argument("--json", help="also write the medians (s) to this JSON file")
    a = ap.parse_args()
    trees: list[str | None] = a.tree or [None]
    runs: list[tuple[str, list[str], str | None]] = [
        (name, args, None) for name, args in REFERENCES.items()
    ]
    for tree in trees:
        label = "" if tree is None else f" [{tree}]"
        runs += [(name + label, args, tree) for name, args in CASES.items()]
    for _, args, tree in runs:  # warm the file cache and the bytecode caches
        cpu_seconds(args, tree)
    times: dict[str, list[float]] = {name: [] for name, _, _ in runs}
    for _ in range(a.rounds):
        for name, args, tree in runs:
            times[name].append(cpu_seconds(args, tree))
    medians = {k: statistics.median(v) for k, v in times.items()}
    print(f"CPU time (user + system), median of {a.rounds} interleaved rounds:")
    for name, m in medians.items():
        lo, hi = min(times[name]), max(times[name])
        print(f"  {name:50s} {m:6.3f} s   (range {lo:.3f}-{hi:.3f})")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"rounds": a.rounds, "median_cpu_s": medians}, f, indent=1)


if __name__ == "__main__":
    main()
