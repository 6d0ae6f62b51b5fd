"""Command line: a thin layer over the public API, testable as ``main([...])``.

``compliant reproduce NAME --out DIR`` writes a seed's reproduction;
``compliant study run SPEC.toml --out DIR [--scheduler ADDRESS | --workers N]`` runs (or
resumes) an optimization study, ``compliant study show DIR`` prints its optima and
``compliant study schedule DIR --out OUT`` fits and verifies its gain schedule, and
``compliant study export SCHEDULE.json --format ros2|c --out OUT`` writes it for a controller;
``compliant report --out DIR`` writes the HTML report of everything in DIR. Every error is
one line on standard error with a non-zero exit code.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

from compliant.errors import CompliantError, ParameterError


def _reproduce_kazerooni(out: Path) -> list[Path]:
    from compliant.reproduce.kazerooni import write_kazerooni_report

    return write_kazerooni_report(out / "kazerooni", progress=sys.stderr)


def _reproduce_amplification(out: Path) -> list[Path]:
    from compliant.reproduce.amplification import write_amplification_report

    return write_amplification_report(out / "amplification", progress=sys.stderr)


#: Reproductions available to ``compliant reproduce NAME``.
REPRODUCTIONS: dict[str, Callable[[Path], list[Path]]] = {
    "amplification": _reproduce_amplification,
    "kazerooni": _reproduce_kazerooni,
}


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return value


#: Options whose value may start with "-" (a negative number): "--q -0.3,0.5" reads as
#: "--q=-0.3,0.5", which argparse would otherwise take for an unknown option.
_SIGNED_OPTIONS = ("--q",)


def _with_option_values(argv: list[str]) -> list[str]:
    out: list[str] = []
    i = 0
    while i < len(argv):
        if argv[i] in _SIGNED_OPTIONS and i + 1 < len(argv):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def _parser() -> argparse.ArgumentParser:
    from compliant import __version__

    parser = argparse.ArgumentParser(
        prog="compliant",
        description="Design and verify interaction controllers of robot manipulators.",
    )
    parser.add_argument("--version", action="version", version=f"compliant {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    ana = sub.add_parser(
        "analyze",
        help="your own robot: the two-port's checks, indices and robust margin",
        description="Build an elastic-joint robot from a URDF and a joint data file (TOML: "
        "stiffness, damping, rotor_inertia lists, optional [gains] KP/KD/KT/KS, wrist_center "
        "a [lock] table of joints fixed at a value and a [design] table of the pole-placement "
        "rule), and evaluate one regulator's two-port at a configuration.",
    )
    ana.add_argument("urdf", type=Path, help="the robot's URDF file")
    ana.add_argument("--joints", type=Path, required=True, help="joint data file (TOML)")
    ana.add_argument(
        "--q",
        required=True,
        help="configuration of the joints that are not locked: comma-separated angles (rad), "
        "negative ones too (--q -0.3,0.5)",
    )
    for option, default, text in (
        ("--slow-pair-hz", 8.0, "frequency of the joints' slow pole pair (Hz)"),
        ("--slow-pair-damping", 0.7, "damping ratio of the slow pair"),
        ("--mode-damping", 0.5, "damping ratio given to the joint modes damped actively"),
        ("--active-damping-max-hz", 100.0, "joint modes up to this frequency are damped by "
         "torque feedback (Hz)"),
    ):  # fmt: skip
        ana.add_argument(
            option,
            type=float,
            default=None,
            help=f"pole-placement rule without [gains]: {text}; default: the joint data "
            f"file's [design], else {default:g}",
        )
    ana.add_argument(
        "--lock",
        action="append",
        default=[],
        metavar="JOINT=VALUE",
        help="fix a joint at a value (rad or m) and remove it, e.g. a gripper's finger; "
        "repeatable; added to the joint data file's [lock] table",
    )
    ana.add_argument("--handle", required=True, help="frame of the operator's force sensor")
    ana.add_argument("--tool", required=True, help="frame of the tool's force sensor")
    ana.add_argument(
        "--axis",
        default="z",
        choices=("x", "y", "z", "rx", "ry", "rz"),
        help="Cartesian axis; default: z (rx, ry, rz need rotational --operator and "
        "--environment ranges)",
    )
    ana.add_argument(
        "--operator",
        default="human",
        metavar="BOX",
        help="the operator's impedance box: a preset (human, stiff_environment) or "
        "m=LO:HI,c=LO:HI,k=LO:HI (kg, N·s/m, N/m; kg·m², N·m·s/rad, N·m/rad on a rotational "
        "axis); default: human, m in [0.1, 4.1] kg, c in [0.01, 41] N·s/m, k in [1, 401] N/m",
    )
    ana.add_argument(
        "--environment",
        default="stiff_environment",
        metavar="BOX",
        help="the environment's impedance box, as --operator; default: stiff_environment, "
        "m in [0.1, 1] kg, c in [50, 300] N·s/m, k in [4e4, 2.6e5] N/m",
    )
    ana.add_argument(
        "--amplification",
        type=float,
        default=5.0,
        help="force amplification β = β_o/β_e (G_e = G_o/β); default: 5",
    )
    ana.add_argument(
        "--structure",
        default="admittance",
        choices=("admittance", "pi", "lead_lag"),
        help="regulator structure (eq. 2.29; G = kp + ki/s; eq. 2.32); default: admittance",
    )
    ana.add_argument("--kp", type=float, default=0.017, help="pi: kp (m/(N·s)); default: 0.017")
    ana.add_argument("--ki", type=float, default=0.01, help="pi: ki (m/(N·s²)); default: 0.01")
    ana.add_argument("--zero", type=float, default=1.0, help="lead_lag: z (rad/s); default: 1")
    ana.add_argument("--pole", type=float, default=1.0, help="lead_lag: p (rad/s); default: 1")
    ana.add_argument(
        "--gain",
        type=float,
        default=0.017,
        help="admittance: β_o/c_v; lead_lag: K_u (m/(N·s)); default: 0.017",
    )
    ana.add_argument(
        "--time-constant",
        type=float,
        default=0.005,
        help="admittance: m_v/c_v (s); default: 0.005",
    )
    ana.add_argument("--out", type=Path, help="folder for the figures")
    sim = sub.add_parser("simulate", help="time-domain interaction simulations")
    sub_sim = sim.add_subparsers(dest="scenario", required=True)
    every = sub_sim.add_parser(
        "report", help="run every scenario; figures and summary.md into OUT/simulation/"
    )
    every.add_argument("--out", type=Path, default=Path("out"), help="default: out")
    impact = sub_sim.add_parser("impact", help="one KUKA impact test of Fig. 2.15")
    impact.add_argument("--gain", type=float, default=0.017, help="β_o/c_v (m/(N·s))")
    impact.add_argument(
        "--surface", default="rubber", help="spring, rubber or aluminium; default: rubber"
    )
    impact.add_argument("--duration", type=float, default=3.0, help="simulated time (s)")
    carlo = sub_sim.add_parser(
        "montecarlo",
        help="KUKA impact runs for operators and environments drawn from the certificate's boxes",
    )
    carlo.add_argument("--gain", type=float, default=0.017, help="β_o/c_v (m/(N·s))")
    carlo.add_argument(
        "--samples", type=int, default=1000, help="uniform samples of the boxes; default: 1000"
    )
    carlo.add_argument("--seed", type=int, default=0, help="seed of the sampling; default: 0")
    carlo.add_argument(
        "--no-vertices", action="store_true", help="leave out the 64 vertices of the boxes"
    )
    carlo.add_argument("--workers", type=int, default=2, help="simulation threads; default: 2")
    report = sub.add_parser(
        "report", help="write one self-contained HTML report of the results in a directory"
    )
    report.add_argument(
        "--out", type=Path, default=Path("out"), help="results directory; default: out"
    )
    rep = sub.add_parser("reproduce", help="reproduce a seed document's examples and figures")
    rep.add_argument("name", choices=sorted(REPRODUCTIONS), help="which reproduction to run")
    rep.add_argument(
        "--out",
        type=Path,
        default=Path("out"),
        help="output directory (results go to OUT/NAME/); default: out",
    )
    study = sub.add_parser("study", help="optimization studies (seed 000, §2.5–2.6)")
    actions = study.add_subparsers(dest="action", required=True)
    run = actions.add_parser(
        "run",
        help="run a study, resuming from what DIR already holds",
        description="Evaluate every unit of the study that DIR does not hold yet, write each "
        "to DIR as it finishes, then assemble the results in DIR/results. By default the "
        "units run on all cores of this machine.",
    )
    run.add_argument("spec", type=Path, help="the study file (TOML, see docs/study.md)")
    run.add_argument("--out", type=Path, required=True, help="results directory")
    where = run.add_mutually_exclusive_group()
    where.add_argument(
        "--scheduler", metavar="ADDRESS", help="run on the Dask scheduler at ADDRESS"
    )
    where.add_argument(
        "--workers",
        metavar="N",
        type=_positive_int,
        help="run on a Dask LocalCluster of N worker processes",
    )
    show = actions.add_parser("show", help="print the optimum table of a finished study")
    show.add_argument("out", type=Path, help="results directory of the study")
    schedule = actions.add_parser(
        "schedule",
        help="fit and verify the gain schedule of a finished study (§2.6.1, Fig. 2.14)",
        description="Fit the optimal admittance gain linearly against the compliance, verify "
        "the scheduled regulator with the certified margin at every configuration and between "
        "them (backing the gain off where needed), and write schedule.json, its figure and "
        "summary.md into DIR.",
    )
    schedule.add_argument("store", type=Path, help="results directory of the study")
    schedule.add_argument("--out", type=Path, required=True, help="output directory")
    schedule.add_argument(
        "--structure", default="admittance", help="the admittance structure (default: admittance)"
    )
    schedule.add_argument("--axis", default="z", choices=("x", "y", "z"), help="default: z")
    schedule.add_argument(
        "--schedule-time-constant",
        action="store_true",
        help="fit m_v/c_v linearly in the compliance too (default: one value the study "
        "evaluated at every configuration)",
    )
    export = actions.add_parser(
        "export",
        help="write a verified gain schedule for a controller (ROS 2 parameters or C99 code)",
        description="Write SCHEDULE.json (from `compliant study schedule`) as a ros2_control-"
        "style YAML parameter file, or as a dependency-free C99 header and source that run "
        "the scheduled admittance at the sample time (docs/controller.md).",
    )
    export.add_argument("schedule", type=Path, help="the schedule (JSON)")
    export.add_argument("--format", required=True, choices=("ros2", "c"), dest="target")
    export.add_argument("--out", type=Path, required=True, help="output directory")
    export.add_argument(
        "--sample-time",
        type=float,
        default=1e-3,
        metavar="T",
        help="controller period in s (default: 0.001, the KUKA LWR's FRI period)",
    )
    export.add_argument(
        "--amplification",
        type=float,
        metavar="BETA",
        help="force amplification β (default: the schedule's, from its study)",
    )
    return parser


def _study_run(spec_path: Path, out: Path, scheduler: str | None, workers: int | None) -> None:
    from compliant.study import DaskExecutor, LocalExecutor, StudySpec, run_study

    spec = StudySpec.from_toml(spec_path)
    if scheduler is not None or workers is not None:
        executor = DaskExecutor(address=scheduler, workers=workers)
    else:
        executor = LocalExecutor()
    run = run_study(spec, out, executor=executor, progress=sys.stderr)
    for path in sorted((run.store / "results").iterdir()):
        print(path)
    from compliant.study.summary import write_study_summary

    for path in write_study_summary(run.results, Path(run.store) / "summary"):
        print(path)


def _regulator(args: argparse.Namespace) -> object:
    """The operator regulator of ``analyze``'s options."""
    from compliant.controllers import PI, Admittance, LeadLag

    if args.structure == "pi":
        return PI(kp=args.kp, ki=args.ki)
    if args.structure == "lead_lag":
        return LeadLag(gain=args.gain, zero=args.zero, pole=args.pole)
    return Admittance(gain=args.gain, time_constant=args.time_constant)


def _study_schedule(
    store: Path, out: Path, structure: str, axis: str, schedule_time_constant: bool
) -> None:
    from compliant.study import (
        ResultsStore,
        StudyResults,
        fit_gain_schedule,
        verify_gain_schedule,
    )
    from compliant.study.summary import write_schedule_summary

    results = StudyResults.load(store)
    schedule = fit_gain_schedule(
        results, structure=structure, axis=axis, schedule_time_constant=schedule_time_constant
    )
    check = verify_gain_schedule(schedule, results.spec, ResultsStore.open(store).configurations)
    for path in write_schedule_summary(check, results, out, structure=structure):
        print(path)
    verified = check.verified
    print(
        f"schedule of {len(check.names)} checked configurations, back-off {check.backoff:g}, "
        f"m_v/c_v = {verified.time_constant:.4g} s, valid for compliance in "
        f"[{verified.compliance_range[0]:.4g}, {verified.compliance_range[1]:.4g}] m/N",
        file=sys.stderr,
    )


def _study_export(
    path: Path, target: str, out: Path, sample_time: float, amplification: float | None
) -> None:
    from compliant.study import GainSchedule
    from compliant.study.export import export_schedule

    schedule = GainSchedule.load(path)
    for written in export_schedule(
        schedule,
        out,
        target,  # type: ignore[arg-type]
        sample_time=sample_time,
        amplification=amplification,
        source=path.name,
    ):
        print(written)


def _study_show(out: Path) -> None:
    import pandas as pd

    from compliant.study import StudyResults

    results = StudyResults.load(out)
    spec = results.spec
    table = results.optimum
    print(f"study {spec.name!r} ({spec.digest[:12]}), results in {out}")
    print(
        f"{table['configuration'].nunique()} configurations x {len(spec.axes)} axes x "
        f"{len(spec.structures)} structures; margin search: {spec.margin.search}; "
        f"normalization: {spec.cost.normalization}, w = {list(spec.cost.weights)}"
    )
    if spec.margin.search != "certified":
        print("margins are grid-limited: admissible sets are not certified over all frequencies")
    print("optimum over the complementary-stable parameter sets:")
    with pd.option_context("display.max_rows", None, "display.width", 200):
        print(table.to_string(index=False, float_format=lambda x: f"{x:.4g}"))


def _simulate(args: argparse.Namespace) -> None:
    if args.scenario == "report":
        from compliant.simulate import write_simulation_report

        print(write_simulation_report(args.out / "simulation", progress=sys.stderr))
        return
    if args.scenario == "montecarlo":
        from compliant.simulate.montecarlo import monte_carlo

        result = monte_carlo(
            args.gain,
            args.samples,
            seed=args.seed,
            vertices=not args.no_vertices,
            workers=args.workers,
        )
        print(result.summary())
        return
    from compliant.simulate import classify, impact_test
    from compliant.simulate.impacts import RULE, SURFACES

    if args.surface not in SURFACES:
        raise ParameterError(
            f"unknown surface {args.surface!r}; expected one of {sorted(SURFACES)}"
        )
    run = impact_test(args.gain, args.surface, duration=args.duration)
    outcome = classify(run, args.gain, args.surface)
    if outcome.classification == "undetermined":
        from compliant.simulate.impacts import RELEASE_WINDOW

        raise ParameterError(
            f"β_o/c_v = {args.gain:g} on {args.surface}: undetermined (run too short: the "
            f"classes are measured up to {RELEASE_WINDOW[1]:g} s, needs --duration >= "
            f"{RELEASE_WINDOW[1]:g}, got {args.duration:g})"
        )
    print(
        f"β_o/c_v = {args.gain:g} on {args.surface}: {outcome.classification} "
        f"(pressing: {outcome.contact_class}, after release: {outcome.release_class}; "
        f"settling time {outcome.settling_time:.3g} s, F_e/F_o = {outcome.mean_ratio:.3g})\n"
        f"  measured, {outcome.evidence}\n  rule: {RULE}"
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``); return the exit code.

    Input errors of the study commands (a malformed study file, a results directory of
    another study) are printed as one line and give exit code 2.
    """
    given = _with_option_values(list(sys.argv[1:] if argv is None else argv))
    if given and given[0].startswith("-") and given[0] not in ("-h", "--help", "--version"):
        # argparse would report the missing command instead of the unknown option.
        print(
            f"compliant: error: unknown option {given[0]!r}; see compliant --help", file=sys.stderr
        )
        return 2
    args = _parser().parse_args(given)
    command = {"study": f"study {getattr(args, 'action', '')}",
               "simulate": f"simulate {getattr(args, 'scenario', '')}"}.get(
        args.command, args.command
    )  # fmt: skip
    try:
        if args.command == "reproduce":
            written = REPRODUCTIONS[args.name](args.out)
            for path in written:
                print(path)
            print(f"wrote {len(written)} files into {args.out / args.name}", file=sys.stderr)
        elif args.command == "analyze":
            from compliant.analyze import (
                DESIGN_OPTIONS,
                analyze_robot,
                load_joint_data,
                parse_box,
                parse_configuration,
                parse_locks,
            )

            joints = load_joint_data(args.joints)
            locks = {**joints.locked, **parse_locks(args.lock)}
            given = {k: getattr(args, k) for k in DESIGN_OPTIONS if getattr(args, k) is not None}
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                report = analyze_robot(
                    args.urdf,
                    dataclasses.replace(joints, locked=locks, design={**joints.design, **given}),
                    parse_configuration(args.q),
                    handle=args.handle,
                    tool=args.tool,
                    axis=args.axis,
                    amplification=args.amplification,
                    out=args.out,
                    regulator=_regulator(args),
                    operator=parse_box(args.operator, args.axis),
                    environment=parse_box(args.environment, args.axis),
                )
            # Each warning once, in the report's words (the report lists those it caught).
            for text in dict.fromkeys(str(w.message) for w in caught):
                if text not in report.text:
                    print(f"compliant analyze: warning: {text}", file=sys.stderr)
            print(report.text)
        elif args.command == "simulate":
            _simulate(args)
        elif args.command == "report":
            from compliant.report import write_report

            print(write_report(args.out))
        elif args.action == "run":
            _study_run(args.spec, args.out, args.scheduler, args.workers)
        elif args.action == "export":
            _study_export(
                args.schedule, args.target, args.out, args.sample_time, args.amplification
            )
        elif args.action == "schedule":
            _study_schedule(
                args.store, args.out, args.structure, args.axis, args.schedule_time_constant
            )
        else:
            _study_show(args.out)
    except (CompliantError, ConnectionError) as err:
        print(f"compliant {command}: error: {err}", file=sys.stderr)
        return 2
    except OSError as err:  # an --out that cannot be created or written
        print(f"compliant {command}: error: {err.strerror or err}: {err.filename}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
