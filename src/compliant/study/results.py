"""Labelled results of a study: one xarray Dataset per structure and level, and the optimum table.

Level 0 of a structure has the dimensions (configuration, axis, *parameters) with the grid
values as coordinates. A refinement level has its own grid at every configuration and axis, so
its dimensions are (configuration, axis, *<parameter>_index) with each parameter a coordinate
over (configuration, axis, <parameter>_index); where a configuration and axis were not refined
(no admissible set before), its coordinates are NaN and its flags −1 ("not evaluated").

Variables (all per parameter set): ``nominal_stable``, ``certified``, ``band_closed``,
``complementary_stable`` and ``admissible`` (flags, int8 with CF ``flag_values``/
``flag_meanings``), ``verdict`` (int8 code of :class:`~compliant.robust.Verdict`: complementary
stable only when certified over (0, ∞); ``admissible`` is what the study ranks, the same for the
certified search and "stable on the analysed band only" for a grid search), ``margin``,
``margin_lower``,
``margin_upper``, ``critical_frequency``, ``capped_by`` (int8 code), ``C_beta``, ``C_T``,
``C_I`` (eqs. 2.23–2.25), ``C_beta_norm``, ``C_T_norm``, ``C_I_norm`` and ``global_cost``
(eqs. 2.26–2.31, NaN where not admissible); per configuration ``joint_angles`` and per
configuration and axis ``compliance`` (the Cartesian compliance of eq. 2.36 along the axis).
The study's TOML is embedded in the attributes. Files are NetCDF (xarray's ``scipy`` engine).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import NDArray

from compliant.errors import StudyIncompleteError
from compliant.robust.result import Verdict
from compliant.study.evaluate import CAPPED_BY, RESULT_FIELDS
from compliant.study.scoring import COSTS, NOT_EVALUATED, Block, admissible, score, verdicts
from compliant.study.spec import TRANSLATIONAL_AXES, StructureSpec, StudySpec
from compliant.study.store import ResultsStore, atomic_write
from compliant.study.units import Grids

__all__ = ["FLAGS", "VERDICTS", "StudyResults", "assemble"]

#: Variables stored as int8 flags.
FLAGS = (
    "evaluated",
    "nominal_stable",
    "certified",
    "band_closed",
    "complementary_stable",
    "admissible",
)
#: The verdicts, by their code in the ``verdict`` variable: those of the margin
#: (:class:`~compliant.robust.Verdict`) and that of a set a pruned evaluation left out.
VERDICTS = (*(str(v) for v in Verdict), NOT_EVALUATED)

_ATTRS: dict[str, dict[str, str]] = {
    "evaluated": {
        "long_name": "verdict decided, by screening or certified margin (false: not needed "
        "for the optimum, pruned)"
    },
    "nominal_stable": {
        "long_name": "nominal coupled loop stable (closed-loop poles, or their certified count)"
    },
    "certified": {"long_name": "certified margin search closed (on the band of band_closed)"},
    "band_closed": {"long_name": "the margin's verdict covers all frequencies (0, inf)"},
    "complementary_stable": {
        "long_name": "complementary stable (eq. 2.11), certified over all frequencies"
    },
    "admissible": {"long_name": "ranked by the study: complementary stable as its search verifies"},
    "verdict": {"long_name": "what the margin establishes (compliant.robust.Verdict)"},
    "margin": {"long_name": "robust stability margin κ* (eq. 2.11)", "units": "1"},
    "margin_lower": {"long_name": "certified lower bound of κ*", "units": "1"},
    "margin_upper": {"long_name": "upper bound of κ* (a destabilizing pair)", "units": "1"},
    "critical_frequency": {"long_name": "frequency where κ* is attained", "units": "rad/s"},
    "capped_by": {"long_name": "what bounds the margin"},
    "C_beta": {"long_name": "amplification cost C_β (eq. 2.23)", "units": "1"},
    "C_T": {"long_name": "transparency cost C_T (eq. 2.24)", "units": "m/(N·s)"},
    "C_I": {"long_name": "ITAE cost C_I (eq. 2.25)", "units": "m·s/N"},
    "C_beta_norm": {"long_name": "normalized C_β (eqs. 2.27–2.28 or 2.30–2.31)", "units": "1"},
    "C_T_norm": {"long_name": "normalized C_T (eqs. 2.27–2.28 or 2.30–2.31)", "units": "1"},
    "C_I_norm": {"long_name": "normalized C_I (eqs. 2.27–2.28 or 2.30–2.31)", "units": "1"},
    "global_cost": {"long_name": "global cost C = wᵀ [C̄_β, C̄_T, C̄_I] (eq. 2.26)", "units": "1"},
}
_SCORED = ("C_beta_norm", "C_T_norm", "C_I_norm", "global_cost")
_CAPPED_NAMES = "none mass zero_frequency infinite_frequency unstable_nominal"


def _package_version() -> str:
    try:
        return version("compliant")
    except PackageNotFoundError:
        return "unknown"


def _compliance(spec: StudySpec, configurations: Sequence[tuple[str, NDArray]]) -> NDArray:
    """Translational diagonal of J K_θ⁻¹ Jᵀ, K_θ = I, at the end effector (eq. 2.36)."""
    robot = spec.robot.build()
    idx = [TRANSLATIONAL_AXES.index(a) for a in spec.axes]
    return np.array([np.diag(robot.cartesian_compliance(q))[idx] for _, q in configurations])


def _flag_name(verdict: str) -> str:
    """A verdict as one CF flag meaning (words joined by underscores)."""
    return "_".join(verdict.replace(":", "").replace(",", "").split())


def _dataset(
    spec: StudySpec,
    structure: StructureSpec,
    level: int,
    configurations: Sequence[tuple[str, NDArray]],
    compliance: NDArray,
    grids: Grids,
    blocks: Mapping[tuple[int, str, int, str], tuple[Mapping[str, NDArray], Block]],
    scored: Mapping[tuple[int, str, int, str], Mapping[str, NDArray]],
) -> xr.Dataset:
    names = list(structure.grids)
    shape = structure.shape
    n_c, n_a = len(configurations), len(spec.axes)
    full = (n_c, n_a, *shape)
    refined = level > 0
    dims = ["configuration", "axis", *(f"{k}_index" if refined else k for k in names)]
    missing = -1 if refined else 0
    data: dict[str, NDArray] = {}
    for name in (*RESULT_FIELDS, "complementary_stable", "admissible", "verdict", *_SCORED):
        if name in FLAGS or name in ("capped_by", "verdict"):
            data[name] = np.full(full, missing, dtype=np.int8)
        else:
            data[name] = np.full(full, np.nan)
    coords_values = {k: np.full((n_c, n_a, g.points), np.nan) for k, g in structure.grids.items()}
    for c in range(n_c):
        for j, a in enumerate(spec.axes):
            key = (level, structure.name, c, a)
            if key not in blocks:
                continue
            _, block = blocks[key]
            for k in names:
                coords_values[k][c, j] = grids[(structure.name, c, a)][k]
            extra = scored[key]
            for name in RESULT_FIELDS:
                data[name][c, j] = np.asarray(block[name]).reshape(shape)
            verdict = verdicts(block)
            codes = np.full(verdict.shape, -1, dtype=np.int8)
            for code, name in enumerate(VERDICTS):
                codes[verdict == name] = code
            data["verdict"][c, j] = codes.reshape(shape)
            stable = verdict == Verdict.COMPLEMENTARY_STABLE
            data["complementary_stable"][c, j] = stable.reshape(shape)
            data["admissible"][c, j] = admissible(block, spec.margin.search).reshape(shape)
            # A set without a margin has no margin flags: −1, "not evaluated".
            skipped = ~np.asarray(block["evaluated"], dtype=bool).reshape(shape)
            for name in (*FLAGS[1:], "capped_by"):
                data[name][c, j][skipped] = -1
            for name in _SCORED:
                data[name][c, j] = extra[name].reshape(shape)
    variables = {}
    for name, values in data.items():
        attrs = dict(_ATTRS[name])
        if name in FLAGS:
            attrs["flag_values"] = np.array([-1, 0, 1], dtype=np.int8)
            attrs["flag_meanings"] = "not_evaluated false true"
        elif name == "capped_by":
            attrs["flag_values"] = np.arange(-1, len(CAPPED_BY), dtype=np.int8)
            attrs["flag_meanings"] = "not_evaluated " + _CAPPED_NAMES
        elif name == "verdict":
            attrs["flag_values"] = np.arange(-1, len(VERDICTS), dtype=np.int8)
            meanings = " ".join(_flag_name(v) for v in VERDICTS)
            attrs["flag_meanings"] = "not_refined " + meanings
        variables[name] = (dims, values, attrs)
    kind = structure.kind
    coords: dict[str, object] = {
        "configuration": [name for name, _ in configurations],
        "axis": list(spec.axes),
        "joint": np.arange(1, len(configurations[0][1]) + 1),
    }
    for k in names:
        attrs = {"units": kind.units[k], "long_name": kind.symbols[k]}
        if refined:
            coords[k] = (["configuration", "axis", f"{k}_index"], coords_values[k], attrs)
        else:
            coords[k] = ([k], coords_values[k][0, 0], attrs)
    variables["joint_angles"] = (
        ["configuration", "joint"],
        np.array([q for _, q in configurations]),
        {"long_name": "joint configuration q", "units": "rad"},
    )
    variables["compliance"] = (
        ["configuration", "axis"],
        compliance,
        {
            "long_name": "Cartesian compliance J K_θ⁻¹ Jᵀ along the axis, K_θ = I N·m/rad "
            "(eq. 2.36)",
            "units": "m/N",
        },
    )
    certified = spec.margin.search == "certified"
    attrs = {
        "title": f"study {spec.name!r}: {structure.name} ({structure.type}), level {level}",
        "structure": structure.name,
        "structure_type": structure.type,
        "equation": kind.equation,
        "level": level,
        "zoom": spec.refinement.zoom**level,
        "normalization": spec.cost.normalization,
        "weights": np.array(spec.cost.weights),
        "amplification": spec.amplification,
        "margin_search": spec.margin.search,
        "verdict": (
            "complementary stability certified over all frequencies (certified lower bound >= 1)"
            if certified
            else "grid-limited: margins searched on the frequency grid only (may be optimistic)"
        ),
        "spec_digest": spec.digest,
        "spec_toml": spec.toml_text,
        "compliant_version": _package_version(),
    }
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def _optimum_rows(
    spec: StudySpec,
    configurations: Sequence[tuple[str, NDArray]],
    compliance: NDArray,
    levels: Sequence[Grids],
    blocks: Mapping[tuple[int, str, int, str], tuple[Mapping[str, NDArray], Block]],
    scored: Mapping[tuple[int, str, int, str], Mapping[str, NDArray]],
) -> pd.DataFrame:
    parameter_names = list(dict.fromkeys(k for s in spec.structures for k in s.grids))
    rows = []
    for c, (config, _) in enumerate(configurations):
        for j, a in enumerate(spec.axes):
            for s in spec.structures:
                keys = [
                    (k, s.name, c, a) for k in range(len(levels)) if (k, s.name, c, a) in blocks
                ]
                row: dict[str, object] = {
                    "configuration": config,
                    "axis": a,
                    "structure": s.name,
                    "level": -1,
                    **{k: np.nan for k in parameter_names},
                    **{k: np.nan for k in (*COSTS, *_SCORED)},
                    "margin": np.nan,
                    "margin_lower": np.nan,
                    "critical_frequency": np.nan,
                    "capped_by": "",
                    "compliance": float(compliance[c, j]),
                    "n_stable": int(
                        sum(admissible(blocks[k][1], spec.margin.search).sum() for k in keys)
                    ),
                    "n_ranked": int(sum(scored[k]["ranked"].sum() for k in keys)),
                    "n_sets": int(sum(blocks[k][1]["margin"].size for k in keys)),
                    "n_evaluated": int(sum(blocks[k][1]["evaluated"].sum() for k in keys)),
                }
                best: tuple[float, tuple[int, str, int, str], int] | None = None
                for key in keys:
                    g = scored[key]["global_cost"]
                    if np.any(np.isfinite(g)):
                        i = int(np.nanargmin(g))
                        if best is None or g[i] < best[0]:
                            best = (float(g[i]), key, i)
                if best is not None:
                    _, key, i = best
                    params, block = blocks[key]
                    row["level"] = key[0]
                    row.update({k: float(params[k][i]) for k in s.grids})
                    row.update({k: float(block[k][i]) for k in COSTS})
                    row.update({k: float(scored[key][k][i]) for k in _SCORED})
                    for k in ("margin", "margin_lower", "critical_frequency"):
                        row[k] = float(block[k][i])
                    row["capped_by"] = CAPPED_BY[int(block["capped_by"][i])]
                rows.append(row)
    return pd.DataFrame(rows)


@dataclass(frozen=True, kw_only=True)
class StudyResults:
    """The results of a study.

    Attributes
    ----------
    spec : StudySpec
        The study.
    datasets : dict of str to tuple of xarray.Dataset
        Structure name → one Dataset per refinement level (see the module docstring).
    optimum : pandas.DataFrame
        One row per configuration × axis × structure: the admissible (complementary-stable,
        verified) parameter set of least global cost over all levels — ``level``, the
        parameters, raw and normalized costs, ``global_cost``, ``margin``, ``margin_lower``,
        ``critical_frequency``, ``capped_by``, ``compliance`` (eq. 2.36 along the axis),
        ``n_stable`` (complementary-stable sets), ``n_ranked`` (those whose weighted costs are
        all defined), ``n_sets`` and ``n_evaluated`` (sets with a margin; fewer than
        ``n_sets`` in a pruned evaluation, whose ``n_stable`` and ``n_ranked`` count the
        evaluated sets only). Where no set is ranked, ``level`` is −1 and the
        values NaN.
    """

    spec: StudySpec
    datasets: dict[str, tuple[xr.Dataset, ...]]
    optimum: pd.DataFrame

    def dataset(self, structure: str, level: int = 0) -> xr.Dataset:
        """The Dataset of one structure and level.

        Parameters
        ----------
        structure : str
            Structure name.
        level : int
            Refinement level.

        Raises
        ------
        KeyError
            If the study has no such structure or level.
        """
        levels = self.datasets[structure]
        if not 0 <= level < len(levels):
            raise KeyError(f"{structure!r} has levels 0..{len(levels) - 1}, not {level}")
        return levels[level]

    def save(self, directory: str | Path) -> list[Path]:
        """Write ``<structure>.L<level>.nc`` files and ``optimum.csv`` into ``directory``.

        Parameters
        ----------
        directory : str or Path
            Created if missing.

        Returns
        -------
        list of Path
            The files written (each atomically).
        """
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        written = []
        for name, levels in self.datasets.items():
            for level, ds in enumerate(levels):
                path = out / f"{name}.L{level}.nc"
                atomic_write(path, lambda f, ds=ds: f.write(ds.to_netcdf(engine="scipy")))
                written.append(path)
        path = out / "optimum.csv"
        text = self.optimum.to_csv(index=False)
        atomic_write(path, lambda f: f.write(text.encode("utf-8")))
        written.append(path)
        return written

    @classmethod
    def load(cls, store: str | Path) -> StudyResults:
        """Read the results of a finished run from its results directory.

        Parameters
        ----------
        store : str or Path
            The directory given to :func:`~compliant.study.run_study` (``--out``).

        Raises
        ------
        StudyStoreError
            If it is not a results store.
        StudyIncompleteError
            If the run has not finished (the results are not assembled yet).
        """
        opened = ResultsStore.open(store)
        spec = opened.spec
        folder = opened.root / "results"
        optimum = folder / "optimum.csv"
        if not optimum.is_file():
            raise StudyIncompleteError(
                f"{opened.root} holds {len(opened.finished())} finished units but no results "
                "yet: run `compliant study run` with the same study file and --out to finish"
            )
        datasets: dict[str, tuple[xr.Dataset, ...]] = {}
        for s in spec.structures:
            levels = []
            for level in range(spec.refinement.levels + 1):
                path = folder / f"{s.name}.L{level}.nc"
                if not path.is_file():
                    raise StudyIncompleteError(f"{path} is missing: rerun the study to rewrite it")
                levels.append(xr.load_dataset(path, engine="scipy"))
            datasets[s.name] = tuple(levels)
        table = pd.read_csv(optimum, keep_default_na=False, na_values=[""])
        table["capped_by"] = table["capped_by"].fillna("").astype(str)
        return cls(spec=spec, datasets=datasets, optimum=table)


def assemble(
    spec: StudySpec,
    configurations: Sequence[tuple[str, NDArray]],
    levels: Sequence[Grids],
    blocks: Mapping[tuple[int, str, int, str], tuple[Mapping[str, NDArray], Block]],
) -> StudyResults:
    """Normalize, score and label the evaluated blocks of a study.

    Parameters
    ----------
    spec : StudySpec
        The study.
    configurations : sequence of (str, ndarray)
        Names and joint vectors (rad).
    levels : sequence of dict
        Per level, the grids evaluated: (structure, configuration index, axis) → parameter →
        values.
    blocks : mapping
        (level, structure, configuration index, axis) → (flat parameters, evaluated block),
        the whole grid in C order.

    Returns
    -------
    StudyResults
    """
    scored: dict[tuple[int, str, int, str], dict[str, NDArray]] = {}
    for c in range(len(configurations)):
        for a in spec.axes:
            keys = {
                s.name: [
                    (k, s.name, c, a) for k in range(len(levels)) if (k, s.name, c, a) in blocks
                ]
                for s in spec.structures
            }
            groups = {s: [blocks[k][1] for k in ks] for s, ks in keys.items()}
            out = score(groups, spec.cost.weights, spec.cost.normalization, spec.margin.search)
            for s, ks in keys.items():
                scored.update(zip(ks, out[s], strict=True))
    compliance = _compliance(spec, configurations)
    datasets = {
        s.name: tuple(
            _dataset(spec, s, level, configurations, compliance, grids, blocks, scored)
            for level, grids in enumerate(levels)
        )
        for s in spec.structures
    }
    table = _optimum_rows(spec, configurations, compliance, levels, blocks, scored)
    return StudyResults(spec=spec, datasets=datasets, optimum=table)
