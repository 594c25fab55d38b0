"""Shared by the scripts that generate a whole document under docs/: print it, and write it
with --write."""

from __future__ import annotations

from pathlib import Path

DOCS = Path(__file__).resolve().parents[1] / "docs"


def emit(lines: list[str], doc_name: str, write: bool) -> None:
    """Print the document made of ``lines``; with ``write``, put it into docs/<doc_name>."""
    text = "\n".join(lines)
    print(text)
    if write:
        path = DOCS / doc_name
        path.write_text(text)
        print("wrote", path)
