"""Command line: a thin layer over the public API, testable as ``main([...])``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path


def _reproduce_kazerooni(out: Path) -> list[Path]:
    from compliant.reproduce.kazerooni import write_kazerooni_report

    return write_kazerooni_report(out / "kazerooni")


def _reproduce_amplification(out: Path) -> list[Path]:
    from compliant.reproduce.amplification import write_amplification_report

    return write_amplification_report(out / "amplification")


#: Reproductions available to ``compliant reproduce NAME``.
REPRODUCTIONS: dict[str, Callable[[Path], list[Path]]] = {
    "amplification": _reproduce_amplification,
    "kazerooni": _reproduce_kazerooni,
}


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="compliant",
        description="Design and verify interaction controllers of robot manipulators.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="reproduce a seed document's examples and figures")
    rep.add_argument("name", choices=sorted(REPRODUCTIONS), help="which reproduction to run")
    rep.add_argument(
        "--out",
        type=Path,
        default=Path("out"),
        help="output directory (results go to OUT/NAME/); default: out",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``); return the exit code."""
    args = _parser().parse_args(argv)
    if args.command == "reproduce":
        written = REPRODUCTIONS[args.name](args.out)
        for path in written:
            print(path)
        print(f"wrote {len(written)} files into {args.out / args.name}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
