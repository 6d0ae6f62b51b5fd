"""Regenerate the numbers the documentation quotes, from the present code.

    .venv/bin/python docs/regenerate.py            # compute, rewrite the blocks
    .venv/bin/python docs/regenerate.py --check    # exit 1 if a block differs from what it writes

Each quoted block of a page of :data:`PAGES` sits between ``<!-- numbers: NAME -->`` and
``<!-- end numbers -->`` and is written here by library code. Nothing in a block is typed by
hand.

- ``table_2_1`` (docs/study.md): ``studies/table_2_1.toml`` (the reference pose, z axis, the
  three structures normalized across, one refinement level) run into
  ``out/docs/table_2_1-<digest>`` (a results store per specification: a rerun reuses its
  finished units; remove it after changing the code): the
  ranking, each structure's optimum and its normalized criteria, next to the seed's Table 2.1.
- ``classical_kuka`` (docs/classical.md): the classical two-port tests against the certified
  margin on the KUKA admittance map of the amplification reproduction.
- ``simulate_impacts``, ``simulate_hand``, ``simulate_pull_off``, ``simulate_limit_cycle``,
  ``simulate_table_limits`` (docs/simulate.md): the nine impact runs with the measured
  quantities behind each class, and the ablations and stability limits of
  ``compliant simulate report``.
"""

from __future__ import annotations

import argparse
import functools
import re
import sys
from pathlib import Path

import numpy as np

from compliant.simulate import ImpactStudy, impact_study
from compliant.study import StudySpec, controller_comparison, ranking_statement, run_study

ROOT = Path(__file__).resolve().parents[1]
#: The pages that hold numbers blocks.
PAGES = (ROOT / "docs" / "study.md", ROOT / "docs" / "classical.md", ROOT / "docs" / "simulate.md")
BLOCK = re.compile(r"(<!-- numbers: (\w+) -->\n)(.*?)(<!-- end numbers -->)", re.DOTALL)


def table_2_1() -> str:
    """The Table 2.1 block: run the study, compare the structures at the reference pose."""
    spec = StudySpec.from_toml(ROOT / "studies" / "table_2_1.toml")
    # One store per specification digest: a changed study never meets an older store.
    store = ROOT / "out" / "docs" / f"table_2_1-{spec.digest[:12]}"
    run = run_study(spec, store, progress=sys.stderr)
    configuration = run.results.optimum["configuration"].iloc[0]
    table = controller_comparison(run.results, configuration, "z", spec.cost.weights)
    units = {s.name: s.kind.units for s in spec.structures}
    lines = [
        f"Computed from `studies/table_2_1.toml` ({configuration}, z axis, w = "
        f"{list(spec.cost.weights)}, normalized across the structures, "
        f"{spec.refinement.levels} refinement level, certified margins; C_I against the "
        f"{spec.cost.itae_reference} of the step response):",
        "",
        "| structure | global cost | seed | optimum | C̄_β | C̄_T | C̄_I | C_β | C_T (m/(N·s)) "
        "| C_I (m·s/N) | margin |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, row in table.iterrows():
        names = list(spec.structure(name).grids)
        if not np.isfinite(row.global_cost):
            lines.append(f"| {name} | not ranked | {row.seed_global:.4g} | | | | | | | | |")
            continue
        params = ", ".join(f"{n} = {row[n]:.4g} {units[name][n]}" for n in names)
        lines.append(
            f"| {name} | {row.global_cost:.4g} | {row.seed_global:.4g} | {params} | "
            f"{row.C_beta_norm:.3g} | {row.C_T_norm:.3g} | {row.C_I_norm:.3g} | "
            f"{row.C_beta:.4g} | {row.C_T:.4g} | {row.C_I:.4g} | {row.margin:.4g} |"
        )
    lines += ["", *ranking_statement(table)]
    return "\n".join(lines) + "\n"


def classical_kuka() -> str:
    """The classical tests against the margin on the KUKA map (the amplification study)."""
    from compliant.reproduce.amplification import GAIN_GRID, TIME_CONSTANT_GRID, amplification_study
    from compliant.reproduce.classical import classical_lines

    study = amplification_study()
    lines = classical_lines(study.classical, GAIN_GRID, TIME_CONSTANT_GRID)
    return "\n".join(lines[3:]) + "\n"  # without the heading


@functools.cache
def _impact_study() -> ImpactStudy:
    """The nine impact runs, run once for every block that quotes them."""
    return impact_study()


def simulate_impacts() -> str:
    """The impact outcomes per gain and surface, and the measured quantities at the top gain."""
    from compliant.simulate.impacts import GAINS, RULE, SURFACES

    study = _impact_study()
    lines = [
        "| β_o/c_v | " + " | ".join(SURFACES) + " | robust margin |",
        "|---|" + "---|" * len(SURFACES) + "---|",
    ]
    for g in GAINS:
        cells = []
        for s in SURFACES:
            o = study.outcomes[(g, s)]
            cell = o.classification
            if o.classification == "settled":
                cell += f", {o.settling_time:.2f} s"
            if study.best.get(s) == g:
                cell += " (best)"
            cells.append(cell)
        m = study.margins[g]
        margin = (
            f"≥ {float(m.margin):.3g}" if str(m.capped_by) == "mass" else f"{float(m.margin):.3g}"
        )
        lines.append(f"| {g:g} | " + " | ".join(cells) + f" | {margin} |")
    lines += ["", f"Rule: {RULE}. Measured at β_o/c_v = {GAINS[-1]:g}:", ""]
    lines += [f"- {s}: {study.outcomes[(GAINS[-1], s)].evidence}" for s in SURFACES]
    return "\n".join(lines) + "\n"


def simulate_hand() -> str:
    """The top gain's impact runs with the 2.1 kg hand."""
    from compliant.simulate import hand_ablation
    from compliant.simulate.report import hand_table

    hands = hand_ablation(_impact_study())
    return hand_table(hands) + "\n\n" + hands.cause() + "\n"


def simulate_pull_off() -> str:
    """The pull-off with the robot's joint gains and with K_P × 0.1."""
    from compliant.simulate import pull_off_ablation

    ablation = pull_off_ablation()
    return ablation.cause() + "\n"


def simulate_limit_cycle() -> str:
    """The vehicle's limit cycle at 200 Hz and without thrust saturation."""
    from compliant.simulate import limit_cycle_ablation
    from compliant.simulate.report import limit_cycle_table

    ablation = limit_cycle_ablation()
    return limit_cycle_table(ablation) + "\n\n" + ablation.cause() + "\n"


def simulate_table_limits() -> str:
    """The table's stability limit, the simulator's bracket and the damping dependence."""
    from compliant.simulate import (
        OneAxisTable,
        contact_stability_bands,
        design_table_impedance,
        simulated_stability_limit,
    )
    from compliant.simulate.report import damping_table
    from compliant.simulate.table import LBF_PER_IN

    table = OneAxisTable.seed_table()
    design = design_table_impedance(table)
    k = table.contact.stiffness
    ((_, limit),) = [b for b in contact_stability_bands(table, design, 0.01) if b[0] <= k <= b[1]]
    ((_, ideal),) = [
        b
        for b in contact_stability_bands(table, design, 0.01, amplifier=False)
        if b[0] <= k <= b[1]
    ]
    found = simulated_stability_limit(table, design, (0.9 * limit, 1.1 * limit))
    return (
        f"Sampled loop with the 1 kHz amplifier: stable up to {limit / LBF_PER_IN:.1f} lbf/in "
        f"({limit:.4g} N/m); with an ideal amplifier {ideal / LBF_PER_IN:.1f} lbf/in. Simulator "
        f"bisection ({len(found.runs)} runs): stable at {found.stable / LBF_PER_IN:.2f} lbf/in, "
        f"growing at {found.unstable / LBF_PER_IN:.2f} lbf/in.\n\n" + damping_table(table) + "\n"
    )


WRITERS = {
    "table_2_1": table_2_1,
    "classical_kuka": classical_kuka,
    "simulate_impacts": simulate_impacts,
    "simulate_hand": simulate_hand,
    "simulate_pull_off": simulate_pull_off,
    "simulate_limit_cycle": simulate_limit_cycle,
    "simulate_table_limits": simulate_table_limits,
}


def main(argv: list[str] | None = None) -> int:
    """Rewrite (or, with ``--check``, compare) every numbers block of :data:`PAGES`."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare instead of writing")
    args = parser.parse_args(argv)
    texts = {page: page.read_text(encoding="utf-8") for page in PAGES}
    names = {page: [m.group(2) for m in BLOCK.finditer(text)] for page, text in texts.items()}
    unknown = sorted({n for ns in names.values() for n in ns} - set(WRITERS))
    if unknown:
        print(f"unknown numbers blocks: {unknown}", file=sys.stderr)
        return 2
    stale = []
    for page, text in texts.items():
        blocks = {name: WRITERS[name]() for name in names[page]}
        if args.check:
            stale += [f"{page}: {n}" for n in names[page] if blocks[n] not in text]
            continue
        new = BLOCK.sub(lambda m, b=blocks: m.group(1) + b[m.group(2)] + m.group(4), text)
        page.write_text(new, encoding="utf-8")
        print(f"wrote {len(blocks)} blocks into {page}")
    for where in stale:
        print(f"{where}: the block differs from what the present code computes")
    return 1 if stale else 0


if __name__ == "__main__":
    raise SystemExit(main())
