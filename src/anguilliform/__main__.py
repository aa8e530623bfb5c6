"""``python -m anguilliform``: the command-line interface."""

from .cli import app

app(prog_name="anguilliform")
