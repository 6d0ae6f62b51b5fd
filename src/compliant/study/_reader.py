"""Study files: TOML → :class:`~compliant.study.StudySpec` with field and line in every error,
and the canonical TOML writer.

The reader checks the file's shape (known keys, TOML types) here and leaves ranges to the
dataclasses' own validation; either way an error names the dotted field and the line where
it is written (the line of its table when the field is missing).
"""

from __future__ import annotations

import difflib
import json
import math
import re
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from compliant.errors import StudySpecError
from compliant.study._lines import Path as KeyPath
from compliant.study._lines import format_path, key_lines, line_of, parse_path
from compliant.study.spec import (
    PARAMETER_SET_LIMIT,
    STRUCTURE_TYPES,
    ConfigurationsSpec,
    CostSpec,
    FrequencyGrid,
    MarginSpec,
    ParameterGrid,
    PathSpec,
    RefinementSpec,
    RobotSpec,
    StructureSpec,
    StudySpec,
)
from compliant.uncertainty import UncertainImpedance

_T = TypeVar("_T")
_REQUIRED = object()
#: Impedance boxes available by name in ``[uncertainty.*] preset``.
PRESETS: dict[str, Callable[[], UncertainImpedance]] = {
    "human": UncertainImpedance.human,
    "stiff_environment": UncertainImpedance.stiff_environment,
}


def _is_number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _is_list(check: Callable[[object], bool]) -> Callable[[object], bool]:
    return lambda v: isinstance(v, list) and all(check(x) for x in v)


#: Kinds of TOML value a field may hold: predicate and wording.
_KINDS: dict[str, tuple[Callable[[object], bool], str]] = {
    "str": (lambda v: isinstance(v, str), "a string"),
    "int": (lambda v: isinstance(v, int) and not isinstance(v, bool), "an integer"),
    "number": (_is_number, "a number"),
    "bool": (lambda v: isinstance(v, bool), "true or false"),
    "numbers": (_is_list(_is_number), "an array of numbers"),
    "strs": (_is_list(lambda v: isinstance(v, str)), "an array of strings"),
    "matrix": (_is_list(_is_list(_is_number)), "an array of arrays of numbers"),
    "table": (lambda v: isinstance(v, dict), "a table"),
    "tables": (_is_list(lambda v: isinstance(v, dict)), "an array of tables"),
}


def _toml_type(value: object) -> str:
    if isinstance(value, bool):
        return "boolean"
    for kind, name in ((str, "string"), (int, "integer"), (float, "float")):
        if isinstance(value, kind):
            return name
    if isinstance(value, list):
        return "array"
    if isinstance(value, dict):
        return "table"
    return type(value).__name__


class _Context:
    def __init__(self, text: str, source: str | None) -> None:
        self.lines = key_lines(text)
        self.source = source

    def error(self, path: KeyPath, message: str) -> StudySpecError:
        return StudySpecError(
            message,
            field=format_path(path) or None,
            line=line_of(self.lines, path),
            source=self.source,
        )


class _Node:
    """A table of the file, the keys read from it, and its path."""

    def __init__(self, data: dict[str, Any], path: KeyPath, ctx: _Context, present: bool) -> None:
        self.data = data
        self.path = path
        self.ctx = ctx
        self.present = present
        self.used: set[str] = set()

    def error(self, key: str | int | None, message: str) -> StudySpecError:
        return self.ctx.error(self.path if key is None else (*self.path, key), message)

    def get(self, key: str, kind: str, default: Any = _REQUIRED) -> Any:
        self.used.add(key)
        if key not in self.data:
            if default is _REQUIRED:
                if not self.present:
                    raise self.error(
                        key, f"is required: the file has no [{format_path(self.path)}] table"
                    )
                typo = self._misspelling_of(key)
                if typo is not None:
                    raise self.error(typo, f"unknown field; did you mean {key!r}?")
                raise self.error(key, "is required (missing)")
            return default
        value = self.data[key]
        check, wording = _KINDS[kind]
        if not check(value):
            if isinstance(value, list) and kind in ("numbers", "strs", "tables"):
                inner = _KINDS[{"numbers": "number", "strs": "str", "tables": "table"}[kind]]
                for i, item in enumerate(value):
                    if not inner[0](item):
                        raise self.ctx.error(
                            (*self.path, key, i),
                            f"must be {inner[1]}, got {_toml_type(item)} {item!r}",
                        )
            raise self.error(key, f"must be {wording}, got {_toml_type(value)} {value!r}")
        return value

    def table(self, key: str, required: bool = False) -> _Node:
        data = self.get(key, "table", _REQUIRED if required else None)
        return _Node(data or {}, (*self.path, key), self.ctx, data is not None)

    def tables(self, key: str) -> list[_Node]:
        items = self.get(key, "tables")
        if not items:
            raise self.error(key, "must hold at least one table")
        return [_Node(d, (*self.path, key, i), self.ctx, True) for i, d in enumerate(items)]

    def _misspelling_of(self, key: str) -> str | None:
        """A key of the table, not read so far, that looks like a misspelt ``key``."""
        unread = [k for k in self.data if k not in self.used and isinstance(k, str)]
        close = difflib.get_close_matches(key, unread, n=1, cutoff=0.6)
        return close[0] if close else None

    def finish(self) -> None:
        """Refuse keys that were not read, naming the nearest known one."""
        extra = [k for k in self.data if k not in self.used]
        if extra:
            first = min(extra, key=lambda k: line_of(self.ctx.lines, (*self.path, k)) or 0)
            close = difflib.get_close_matches(str(first), sorted(self.used), n=1, cutoff=0.6)
            if close:
                raise self.error(first, f"unknown field; did you mean {close[0]!r}?")
            known = ", ".join(sorted(self.used))
            raise self.error(first, f"unknown field; expected one of {known}")

    def build(self, cls: Callable[..., _T], **kwargs: Any) -> _T:
        """``cls(**kwargs)``, its errors placed at their field under this table."""
        try:
            return cls(**kwargs)
        except StudySpecError as err:
            raise self.ctx.error((*self.path, *parse_path(err.field or "")), err.reason) from None


# -- tables ---------------------------------------------------------------------------------


def _frequency(node: _Node, key: str, default: FrequencyGrid | None) -> FrequencyGrid | None:
    if key not in node.data:
        node.used.add(key)
        return default
    sub = node.table(key)
    grid = sub.build(
        FrequencyGrid,
        min=sub.get("min", "number"),
        max=sub.get("max", "number"),
        points=sub.get("points", "int"),
    )
    sub.finish()
    return grid


def _robot(node: _Node, base: Path) -> RobotSpec:
    model = node.get("model", "str")
    urdf = node.get("urdf", "str", None)
    if urdf is not None and not urdf.lstrip().startswith("<"):
        path = Path(urdf) if Path(urdf).is_absolute() else base / urdf
        try:
            urdf = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as err:
            raise node.error("urdf", f"cannot read the URDF file {str(path)!r}: {err}") from None
    kw: dict[str, Any] = {"model": model, "urdf": urdf}
    for name in ("stiffness", "damping", "rotor_inertia"):
        kw[name] = node.get(name, "numbers", None)
    if "gains" in node.data:
        gains = node.table("gains")
        kw["gains"] = tuple(gains.get(n, "numbers") for n in RobotSpec.GAIN_NAMES)
        gains.finish()
    else:
        node.used.add("gains")
    if "frames" in node.data:
        frames = node.table("frames")
        kw["frames"] = tuple(frames.get(n, "str") for n in RobotSpec.FRAME_NAMES)
        frames.finish()
    else:
        node.used.add("frames")
    node.finish()
    return node.build(RobotSpec, **kw)


def _configurations(node: _Node) -> ConfigurationsSpec:
    kw: dict[str, Any] = {
        "poses": tuple(node.get("poses", "strs", [])),
        "trajectory": node.get("trajectory", "str", None),
    }
    if "joints" in node.data:
        joints = node.table("joints")
        kw["joints"] = {name: tuple(joints.get(name, "numbers")) for name in joints.data}
        joints.finish()
    else:
        node.used.add("joints")
    if "path" in node.data:
        path = node.table("path")
        guess = path.data.get("initial_guess")
        kw["path"] = path.build(
            PathSpec,
            start=tuple(path.get("start", "numbers")),
            end=tuple(path.get("end", "numbers")),
            points=path.get("points", "int"),
            initial_guess=(
                path.get("initial_guess", "str")
                if isinstance(guess, str) or guess is None
                else tuple(path.get("initial_guess", "numbers"))
            ),
            rotation=(
                None
                if "rotation" not in path.data
                else tuple(tuple(r) for r in path.get("rotation", "matrix"))
            ),
            frame=path.get("frame", "str", None),
        )
        path.used.add("rotation")
        path.finish()
    else:
        node.used.add("path")
    node.finish()
    return node.build(ConfigurationsSpec, **kw)


def _structure(node: _Node) -> StructureSpec:
    kind = node.get("type", "str")
    if kind not in STRUCTURE_TYPES:
        raise node.error(
            "type", f"must be one of {', '.join(map(repr, STRUCTURE_TYPES))}, got {kind!r}"
        )
    name = node.get("name", "str", kind)
    grids = {}
    for parameter in STRUCTURE_TYPES[kind].parameters:
        sub = node.table(parameter, required=True)
        grids[parameter] = sub.build(
            ParameterGrid,
            min=sub.get("min", "number"),
            max=sub.get("max", "number"),
            points=sub.get("points", "int"),
            scale=sub.get("scale", "str", "log"),
        )
        sub.finish()
    node.finish()
    return node.build(StructureSpec, type=kind, grids=grids, name=name)


def _box(node: _Node, default: str) -> UncertainImpedance:
    if not node.present:
        return PRESETS[default]()
    preset = node.get("preset", "str", None)
    if preset is not None:
        if preset not in PRESETS:
            raise node.error(
                "preset", f"must be one of {', '.join(map(repr, PRESETS))}, got {preset!r}"
            )
        node.finish()
        return PRESETS[preset]()
    ranges = {}
    for key, unit, positive in (("m", "kg", True), ("c", "N·s/m", False), ("k", "N/m", False)):
        pair = node.get(key, "numbers")
        if len(pair) != 2:
            raise node.error(key, f"must be a [low, high] pair ({unit}), got {pair!r}")
        lo, hi = (float(v) for v in pair)
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
            raise node.error(
                key, f"must be a finite [low, high] pair with low <= high, got {pair!r}"
            )
        if (lo <= 0) if positive else (lo < 0):
            bound = "> 0" if positive else ">= 0"
            raise node.error(
                key, f"low must be {bound} ({unit}) for a passive impedance, got {lo!r}"
            )
        ranges[key] = (lo, hi)
    node.finish()
    return UncertainImpedance(**ranges, motion="translational")


def read_spec(text: str, *, source: str | None, base: Path) -> StudySpec:
    """Parse and validate a study file; see :meth:`StudySpec.from_text`."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        match = re.search(r"at line (\d+)", str(err))
        line = int(match.group(1)) if match else None
        key = None
        if line is not None and line <= len(text.split("\n")):
            found = re.match(r"\s*([A-Za-z0-9_.\-\"' ]+?)\s*=", text.split("\n")[line - 1])
            key = found.group(1).strip() if found else None
        raise StudySpecError(
            f"TOML syntax error: {err}", field=key, line=line, source=source
        ) from None
    ctx = _Context(text, source)
    root = _Node(data, (), ctx, True)

    study = root.table("study")
    header = {
        "name": study.get("name", "str", "study"),
        "description": study.get("description", "str", ""),
        "amplification": study.get("amplification", "number", 5.0),
        "axes": tuple(study.get("axes", "strs", ["x", "y", "z"])),
    }
    study.finish()
    robot_node = root.table("robot", required=True)
    robot = _robot(robot_node, base)
    configurations_node = root.table("configurations", required=True)
    configurations = _configurations(configurations_node)
    structures = tuple(_structure(n) for n in root.tables("structures"))

    refinement = root.table("refinement")
    refine = refinement.build(
        RefinementSpec,
        levels=refinement.get("levels", "int", 0),
        zoom=refinement.get("zoom", "number", 5.0),
    )
    refinement.finish()

    uncertainty = root.table("uncertainty")
    operator = _box(uncertainty.table("operator"), "human")
    environment = _box(uncertainty.table("environment"), "stiff_environment")
    uncertainty.finish()

    cost_node = root.table("cost")
    cost = cost_node.build(
        CostSpec,
        weights=tuple(cost_node.get("weights", "numbers", [1.0, 1.0, 1.0])),
        normalization=cost_node.get("normalization", "str", "structure"),
        frequency=_frequency(cost_node, "frequency", CostSpec().frequency),
        itae_horizon=cost_node.get("itae_horizon", "number", 1.0),
        itae_samples=cost_node.get("itae_samples", "int", 1001),
        itae_reference=cost_node.get("itae_reference", "str", "asymptote"),
    )
    cost_node.finish()

    margin_node = root.table("margin")
    margin = margin_node.build(
        MarginSpec,
        search=margin_node.get("search", "str", "certified"),
        extend=margin_node.get("extend", "bool", True),
        frequency=_frequency(margin_node, "frequency", None),
        evaluation=margin_node.get("evaluation", "str", "pruned"),
    )
    margin_node.finish()

    hardware = root.table("hardware")
    min_time_constant = hardware.get("min_time_constant", "number", 0.005)
    hardware.finish()
    execution = root.table("execution")
    chunk_size = execution.get("chunk_size", "int", 250)
    limit = execution.get("parameter_set_limit", "int", PARAMETER_SET_LIMIT)
    execution.finish()
    root.finish()

    spec = root.build(
        StudySpec,
        **header,
        robot=robot,
        configurations=configurations,
        structures=structures,
        refinement=refine,
        operator=operator,
        environment=environment,
        cost=cost,
        margin=margin,
        min_time_constant=min_time_constant,
        chunk_size=chunk_size,
        parameter_set_limit=limit,
        source=text,
    )
    built = robot_node.build(robot.checked_build)
    configurations_node.build(configurations.check, robot=built, model=robot.model)
    return spec


# -- writer ---------------------------------------------------------------------------------

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(key: str) -> str:
    return key if _BARE_KEY.match(key) else _string(key)


def _string(text: str) -> str:
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007F")


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def _has_tables(value: Any) -> bool:
    if isinstance(value, dict):
        return any(_has_tables(v) or isinstance(v, dict) for v in value.values())
    return isinstance(value, list) and any(isinstance(v, dict) for v in value)


def _section(value: Any, depth: int) -> bool:
    """Written as a [table] or [[array]] section rather than inline."""
    if isinstance(value, list):
        return bool(value) and all(isinstance(v, dict) for v in value)
    return isinstance(value, dict) and (depth == 0 or _has_tables(value))


def _emit(lines: list[str], path: list[str], table: dict[str, Any]) -> None:
    depth = len(path)
    for key, value in table.items():
        if not _section(value, depth):
            lines.append(f"{_key(key)} = {_value(value)}")
    for key, value in table.items():
        if not _section(value, depth):
            continue
        sub = [*path, _key(key)]
        if isinstance(value, list):
            for item in value:
                lines += ["", f"[[{'.'.join(sub)}]]"]
                _emit(lines, sub, item)
        else:
            lines += ["", f"[{'.'.join(sub)}]"]
            _emit(lines, sub, value)


def dump_toml(data: dict[str, Any]) -> str:
    """Write nested tables as a TOML document.

    Tables at the top level become ``[sections]``, lists of tables ``[[arrays]]``, nested
    tables of plain values inline tables.

    Parameters
    ----------
    data : dict
        Tables of str, int, float, bool, lists and tables.

    Returns
    -------
    str
    """
    lines: list[str] = []
    _emit(lines, [], data)
    return "\n".join(lines).lstrip("\n") + "\n"
