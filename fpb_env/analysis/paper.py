"""Reproduction of Wang, Chung & Liao (1998): the paper's records, Table II and its studies.

The one import path of the reproduction (also ``fpb_env.paper``), re-exporting its parts:
:mod:`~fpb_env.analysis.table2` (records, the nine runs, the comparison),
:mod:`~fpb_env.analysis.findings` (the reductions and findings the text quotes),
:mod:`~fpb_env.analysis.studies` (the gamma and beta studies) and
:mod:`~fpb_env.analysis.report` (Markdown, JSON and the overwrite check).
Used by ``fpb-env reproduce table2|figures`` and the tests. Imports only numpy and the library
at import time (no plotting, no progress bars).
"""

from __future__ import annotations

from .findings import (  # noqa: F401
    REDUCTIONS,
    qualitative_findings,
    reductions,
    text_ratios,
)
from .report import (  # noqa: F401
    check_writable,
    format_findings_markdown,
    format_reductions_markdown,
    format_summary_markdown,
    format_table2_markdown,
    to_jsonable,
)
from .studies import (  # noqa: F401
    BETAS,
    GAMMAS,
    STUDY_QUANTITIES,
    abutment_flexibility_study,
    deck_displacement_grows,
    format_study_markdown,
    study_findings,
    weight_study,
)
from .table2 import (  # noqa: F401
    CONFIG_TITLES,
    CONFIGURATIONS,
    EL_CENTRO_TIME_FACTOR,
    PAPER_RECORD_FILES,
    QUANTITIES,
    RECORD_TITLES,
    UNITS,
    W_PAPER,
    Progress,
    check_dt,
    compare_table2,
    load_paper_table2,
    paper_records,
    paper_table_path,
    run_configurations,
    table2,
    table_entries,
)

__all__ = [
    "PAPER_RECORD_FILES",
    "RECORD_TITLES",
    "CONFIGURATIONS",
    "CONFIG_TITLES",
    "QUANTITIES",
    "UNITS",
    "EL_CENTRO_TIME_FACTOR",
    "W_PAPER",
    "Progress",
    "paper_records",
    "paper_table_path",
    "load_paper_table2",
    "check_dt",
    "table_entries",
    "run_configurations",
    "table2",
    "compare_table2",
    "REDUCTIONS",
    "reductions",
    "text_ratios",
    "qualitative_findings",
    "GAMMAS",
    "BETAS",
    "STUDY_QUANTITIES",
    "abutment_flexibility_study",
    "weight_study",
    "deck_displacement_grows",
    "study_findings",
    "format_study_markdown",
    "format_table2_markdown",
    "format_summary_markdown",
    "format_findings_markdown",
    "format_reductions_markdown",
    "check_writable",
    "to_jsonable",
]
