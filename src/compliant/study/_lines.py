"""Line numbers of the keys of a TOML document (``tomllib`` reports none).

:func:`key_lines` scans a document that ``tomllib`` has already accepted and maps every key
path — table headers, keys, dotted keys, keys of inline tables, elements of arrays of tables
and of arrays of inline tables — to the 1-based line where it is written. A path is a tuple of
keys (str) and array indices (int), e.g. ``("structures", 0, "gain", "points")``.
"""

from __future__ import annotations

Path = tuple[str | int, ...]

_BARE = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-")
_ESCAPES = {'"': '"', "\\": "\\", "b": "\b", "f": "\f", "n": "\n", "r": "\r", "t": "\t"}


def format_path(path: Path) -> str:
    """``("structures", 0, "gain")`` → ``"structures[0].gain"``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else part
    return out


class _Scanner:
    def __init__(self, text: str) -> None:
        self.text = text
        self.i = 0
        self.line = 1
        self.lines: dict[Path, int] = {}
        self.arrays: dict[Path, int] = {}  # array-of-tables path → elements so far

    # -- characters -----------------------------------------------------------------------

    def peek(self, k: int = 0) -> str:
        j = self.i + k
        return self.text[j] if j < len(self.text) else ""

    def advance(self, k: int = 1) -> None:
        for _ in range(k):
            if self.i < len(self.text):
                if self.text[self.i] == "\n":
                    self.line += 1
                self.i += 1

    def skip_blank(self, newlines: bool) -> None:
        """Skip spaces, tabs, comments and (if ``newlines``) line breaks."""
        while self.i < len(self.text):
            c = self.peek()
            if c in " \t\r" or (newlines and c == "\n"):
                self.advance()
            elif c == "#":
                while self.peek() not in ("\n", ""):
                    self.advance()
            else:
                return

    def record(self, path: Path, line: int) -> None:
        self.lines.setdefault(path, line)

    # -- keys and strings -----------------------------------------------------------------

    def string(self) -> str:
        """A basic or literal string, single- or multi-line; the cursor is on its quote."""
        quote = self.peek()
        triple = self.peek(1) == quote and self.peek(2) == quote
        self.advance(3 if triple else 1)
        out = []
        while self.i < len(self.text):
            c = self.peek()
            if triple and c == quote and self.peek(1) == quote and self.peek(2) == quote:
                self.advance(3)
                while self.peek() == quote:  # up to two quotes may end the content
                    out.append(quote)
                    self.advance()
                return "".join(out)
            if not triple and c == quote:
                self.advance()
                return "".join(out)
            if quote == '"' and c == "\\":
                nxt = self.peek(1)
                self.advance(2)
                if nxt in ("u", "U"):
                    width = 4 if nxt == "u" else 8
                    code = self.text[self.i : self.i + width]
                    self.advance(width)
                    out.append(chr(int(code, 16)))
                else:
                    out.append(_ESCAPES.get(nxt, nxt))
                continue
            out.append(c)
            self.advance()
        return "".join(out)

    def key(self) -> list[str]:
        """A possibly dotted key; the cursor ends on the character after it."""
        parts = []
        while True:
            self.skip_blank(newlines=False)
            c = self.peek()
            if c in ('"', "'"):
                parts.append(self.string())
            else:
                start = self.i
                while self.peek() in _BARE and self.peek() != "":
                    self.advance()
                parts.append(self.text[start : self.i])
            self.skip_blank(newlines=False)
            if self.peek() != ".":
                return parts
            self.advance()

    def resolve(self, parts: list[str]) -> Path:
        """Header key parts with the current element index of every array of tables."""
        path: Path = ()
        for part in parts:
            path = (*path, part)
            if path in self.arrays:
                path = (*path, self.arrays[path] - 1)
        return path

    # -- values ---------------------------------------------------------------------------

    def value(self, path: Path) -> None:
        c = self.peek()
        if c in ('"', "'"):
            self.string()
        elif c == "[":
            self.array(path)
        elif c == "{":
            self.inline_table(path)
        else:
            while self.peek() not in ("", ",", "]", "}", "#", "\n"):
                self.advance()

    def array(self, path: Path) -> None:
        self.advance()  # "["
        index = 0
        while self.i < len(self.text):
            self.skip_blank(newlines=True)
            c = self.peek()
            if c == "]":
                self.advance()
                return
            if c == ",":
                index += 1
                self.advance()
                continue
            self.record((*path, index), self.line)
            self.value((*path, index))

    def inline_table(self, path: Path) -> None:
        self.advance()  # "{"
        while self.i < len(self.text):
            self.skip_blank(newlines=True)
            c = self.peek()
            if c == "}":
                self.advance()
                return
            if c == ",":
                self.advance()
                continue
            self.key_value(path)

    def key_value(self, table: Path) -> None:
        line = self.line
        parts = self.key()
        for k in range(1, len(parts) + 1):
            self.record((*table, *parts[:k]), line)
        self.skip_blank(newlines=False)
        if self.peek() == "=":
            self.advance()
        self.skip_blank(newlines=False)
        self.value((*table, *parts))

    # -- document -------------------------------------------------------------------------

    def document(self) -> dict[Path, int]:
        table: Path = ()
        while self.i < len(self.text):
            self.skip_blank(newlines=True)
            if self.i >= len(self.text):
                break
            line = self.line
            if self.peek() == "[" and self.peek(1) == "[":
                self.advance(2)
                parts = self.key()
                parent = self.resolve(parts[:-1])
                array = (*parent, parts[-1])
                count = self.arrays.get(array, 0)
                self.arrays[array] = count + 1
                table = (*array, count)
                self.record(array, line)
                self.record(table, line)
                self.advance(2)  # "]]"
            elif self.peek() == "[":
                self.advance()
                table = self.resolve(self.key())
                for k in range(1, len(table) + 1):
                    self.record(table[:k], line)
                self.advance()  # "]"
            else:
                self.key_value(table)
            # The rest of the line holds at most a comment.
            while self.peek() not in ("\n", ""):
                self.advance()
        return self.lines


def key_lines(text: str) -> dict[Path, int]:
    """Map every key path of a valid TOML document to its 1-based line.

    Parameters
    ----------
    text : str
        A TOML document that :func:`tomllib.loads` accepts.

    Returns
    -------
    dict of tuple to int
        Key path → line. For an element of an array of tables the header's line; for the keys
        of an inline table the line where each key is written.

    Examples
    --------
    >>> lines = key_lines('a = 1\\n[[s]]\\nb = {c = 2}\\n[[s]]\\nb = 3\\n')
    >>> lines[("a",)], lines[("s", 0, "b", "c")], lines[("s", 1, "b")]
    (1, 3, 5)
    """
    return _Scanner(text).document()


def line_of(lines: dict[Path, int], path: Path) -> int | None:
    """Line of ``path``, or of its longest prefix that is written in the file (None if none).

    Parameters
    ----------
    lines : dict of tuple to int
        From :func:`key_lines`.
    path : tuple
        Key path.
    """
    for k in range(len(path), 0, -1):
        if path[:k] in lines:
            return lines[path[:k]]
    return None


def parse_path(text: str) -> Path:
    """``"structures[0].gain"`` → ``("structures", 0, "gain")`` (inverse of :func:`format_path`).

    Parameters
    ----------
    text : str
        A path written by :func:`format_path` (keys without dots or brackets).
    """
    out: list[str | int] = []
    for part in text.split(".") if text else []:
        name, *indices = part.split("[")
        if name:
            out.append(name)
        out += [int(i.rstrip("]")) for i in indices]
    return tuple(out)
