"""The examples in the README and the documentation print what the text says they print.

Every ```python block of a page is run in order in one namespace (in a temporary directory);
a ```text block right after a python block is its expected standard output. Numbers are
compared to a relative 1e-6 (the last printed digits depend on the BLAS), everything else
exactly up to whitespace.
"""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = ["README.md", "docs/index.md", "docs/own_robot.md", "docs/classical.md"]
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
BLOCK = re.compile(r"```(python|text)\n(.*?)```", re.DOTALL)


def _examples(page: str) -> list[tuple[str, str | None]]:
    blocks = BLOCK.findall((ROOT / page).read_text(encoding="utf-8"))
    out = []
    for i, (kind, body) in enumerate(blocks):
        if kind != "python":
            continue
        nxt = blocks[i + 1] if i + 1 < len(blocks) else None
        out.append((body, nxt[1] if nxt and nxt[0] == "text" else None))
    return out


def _same(got: str, want: str) -> bool:
    words = lambda s: NUMBER.sub("#", " ".join(s.split()))  # noqa: E731
    if words(got) != words(want):
        return False
    pairs = zip(NUMBER.findall(got), NUMBER.findall(want), strict=True)
    return all(abs(float(a) - float(b)) <= 1e-6 * max(abs(float(b)), 1e-12) for a, b in pairs)


@pytest.mark.parametrize("page", PAGES)
def test_page_examples_print_what_the_page_says(page, tmp_path, monkeypatch):
    examples = _examples(page)
    assert examples, f"{page} has no python example"
    assert any(expected is not None for _, expected in examples), f"{page} shows no output"
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {}
    for code, expected in examples:
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer):
            exec(compile(code, page, "exec"), namespace)
        if expected is not None:
            assert _same(buffer.getvalue(), expected), (
                f"{page}: the example printed\n{buffer.getvalue()}\nthe page says\n{expected}"
            )
