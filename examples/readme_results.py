"""Write README.md's results headline from a reproduction's paper.json (never by hand).

python examples/readme_results.py reproduction/paper.json README.md

Replaces the text between the README's ``<!-- claims-headline -->`` and
``<!-- /claims-headline -->`` markers with
:func:`anguilliform.experiments.paper_claims.results_paragraph`.
"""

import json
import re
import sys
from pathlib import Path

from anguilliform.experiments.paper_claims import results_paragraph

paper_path = Path(sys.argv[1] if len(sys.argv) > 1 else "reproduction/paper.json")
readme = Path(sys.argv[2] if len(sys.argv) > 2 else "README.md")
paper = json.loads(paper_path.read_text())
if paper["mode"] != "full":
    sys.exit(f"{paper_path}: mode {paper['mode']!r}; the README quotes a full reproduction only")
text = readme.read_text()
block = re.compile(r"(<!-- claims-headline -->\n)(.*?\n)?(<!-- /claims-headline -->)", re.S)
if not block.search(text):
    sys.exit(f"{readme}: no <!-- claims-headline --> ... <!-- /claims-headline --> block")
new = block.sub(lambda m: m.group(1) + results_paragraph(paper) + "\n" + m.group(3), text)
readme.write_text(new)
print(f"{readme}: results headline from {paper_path}: {paper['headline']}")
