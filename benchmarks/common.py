"""What the benchmark scripts share: their two output flags and how they report.

Every script prints a Markdown table; ``--json`` adds one JSON object as the last line and
``--out FILE`` writes it to a file (``make bench`` keeps them in ``benchmarks/results/``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any


def parser(doc: str) -> argparse.ArgumentParser:
    """An argument parser with ``--json`` and ``--out``; ``doc`` is the script's docstring."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument("--json", action="store_true", help="print one JSON object last")
    p.add_argument("--out", help="also write the JSON object to this file")
    return p


def emit(result: dict[str, Any], args: argparse.Namespace,
         saved: dict[str, Any] | None = None) -> dict[str, Any]:
    """Write ``saved`` (default ``result``) to ``--out`` and print ``result`` for ``--json``."""
    if args.out:
        Path(args.out).write_text(json.dumps(saved or result, indent=1))
    if args.json:
        print(json.dumps(result))
    return result
