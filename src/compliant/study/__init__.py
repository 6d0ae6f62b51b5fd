"""Optimization studies over configurations, axes, regulator structures and their grids.

Seed 000, §2.5.2, §2.6 and app. 2.9.2: a :class:`StudySpec` (read from a TOML file with
:meth:`StudySpec.from_toml`) is split into units (configuration × axis × structure × grid
chunk); :func:`run_study` evaluates them on all cores of this machine or on a Dask cluster,
writes each finished unit to a :class:`ResultsStore` (so a killed run resumes where it
stopped), refines around the optimum level by level, and assembles :class:`StudyResults`:
labelled xarray Datasets and the table of optima over the complementary-stable sets. From the
results, :func:`controller_comparison` gives the analogue of Table 2.1 and
:func:`fit_gain_schedule` the :class:`GainSchedule` of §2.6.1, checked by
:func:`verify_gain_schedule`.
"""

from compliant.study.comparison import (
    SEED_TABLE_2_1,
    controller_comparison,
    dataset_block,
    grid_edges,
    ranking_statement,
)
from compliant.study.evaluate import CAPPED_BY, RESULT_FIELDS, evaluate_unit
from compliant.study.execute import DaskExecutor, Executor, LocalExecutor, StudyRun, run_study
from compliant.study.results import StudyResults, assemble
from compliant.study.schedule import (
    GainSchedule,
    ScheduleCheck,
    evaluated_time_constant,
    fit_gain_schedule,
    verify_gain_schedule,
)
from compliant.study.scoring import COSTS, admissible, optimum, score
from compliant.study.spec import (
    STRUCTURE_TYPES,
    TRANSLATIONAL_AXES,
    ConfigurationsSpec,
    CostSpec,
    FrequencyGrid,
    MarginSpec,
    ParameterGrid,
    PathSpec,
    RefinementSpec,
    RobotSpec,
    StructureSpec,
    StructureType,
    StudySpec,
)
from compliant.study.store import ResultsStore
from compliant.study.units import Unit, chunk_grid, level_zero_grids, refined_grid

__all__ = [
    "CAPPED_BY",
    "COSTS",
    "RESULT_FIELDS",
    "SEED_TABLE_2_1",
    "STRUCTURE_TYPES",
    "TRANSLATIONAL_AXES",
    "ConfigurationsSpec",
    "CostSpec",
    "DaskExecutor",
    "Executor",
    "FrequencyGrid",
    "GainSchedule",
    "LocalExecutor",
    "MarginSpec",
    "ParameterGrid",
    "PathSpec",
    "RefinementSpec",
    "ResultsStore",
    "RobotSpec",
    "ScheduleCheck",
    "StructureSpec",
    "StructureType",
    "StudyResults",
    "StudyRun",
    "StudySpec",
    "Unit",
    "admissible",
    "assemble",
    "chunk_grid",
    "controller_comparison",
    "dataset_block",
    "evaluate_unit",
    "evaluated_time_constant",
    "fit_gain_schedule",
    "grid_edges",
    "level_zero_grids",
    "optimum",
    "ranking_statement",
    "refined_grid",
    "run_study",
    "score",
    "verify_gain_schedule",
]
