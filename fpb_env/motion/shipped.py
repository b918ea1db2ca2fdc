"""The paper's three records, shipped with the package, and how a records folder overrides them.

Wang, Chung & Liao (1998), Table II, uses El Centro 1940 N-S, Kobe 1995 JMA N-S and Mexico City
1985 SCT1 E-W. They ship as package data in ``fpb_env/data/records/`` (the ``#``-header, one value
per line, g format of :func:`~fpb_env.motion.records.load_single_column`), with a ``records.json``
and a ``README.md`` that give each record's event, station, component, units and conversion,
original source and redistribution terms as far as they are known.

The rule for a records folder (``--records DIR`` of the commands, ``records_dir`` here): a file in
the folder *replaces* the shipped file of the same name; a paper record the folder lacks comes from
the package. Commands that read more than the paper's three (``fpb-env compare``) also *add* the
folder's other records. A relative folder is relative to the current directory, like every other
path a command takes (``models/`` included).

Records are returned on their true time bases, acceleration in m/s^2 (``GroundMotion``).
"""

from __future__ import annotations

from pathlib import Path

from .ground_motion import GroundMotion
from .records import load_record

__all__ = [
    "PAPER_RECORD_FILES",
    "load_paper_record",
    "paper_data_dir",
    "paper_record_path",
    "paper_records_dir",
]

# key -> file name, in Table II's order
PAPER_RECORD_FILES = {
    "el_centro": "elcentro_1940_ns.txt",
    "kobe": "kobe_1995_jma_ns.txt",
    "mexico": "mexico_1985_sct1_ew.txt",
}
_DATA = Path(__file__).resolve().parent.parent / "data"


def paper_data_dir() -> Path:
    """The package's data folder, ``fpb_env/data`` (``records/`` and ``paper/``) [path]."""
    return _DATA


def paper_records_dir() -> Path:
    """The folder of the shipped paper records, ``fpb_env/data/records``.

    Returns
    -------
    Path
        A folder holding ``elcentro_1940_ns.txt``, ``kobe_1995_jma_ns.txt``,
        ``mexico_1985_sct1_ew.txt``, ``records.json`` (metadata and provenance) and ``README.md``.
        It can be passed wherever a records folder is taken (``--records``, ``load_folder``).
    """
    return _DATA / "records"


def _key(name: str) -> str:
    """``"kobe"``, ``"kobe_1995_jma_ns"`` or ``"kobe_1995_jma_ns.txt"`` -> ``"kobe"``."""
    if isinstance(name, str):
        for key, fname in PAPER_RECORD_FILES.items():
            if name in (key, fname, fname.removesuffix(".txt")):
                return key
    choices = ", ".join(repr(k) for k in PAPER_RECORD_FILES)
    raise ValueError(f"name must be one of the paper's records ({choices}, or their file names), got {name!r}")


def paper_record_path(name: str, records_dir: str | Path | None = None) -> Path:
    """The file of one paper record: ``records_dir``'s file of that name if it has one, else the shipped one.

    Parameters
    ----------
    name : str
        ``"el_centro"``, ``"kobe"`` or ``"mexico"``, or the record's file name (with or without ``.txt``).
    records_dir : str or Path, optional
        A folder whose file of the same name replaces the shipped one.

    Returns
    -------
    Path
        The file to read.

    Raises
    ------
    ValueError
        An unknown ``name``.
    NotADirectoryError
        ``records_dir`` is given but is not a folder.
    """
    fname = PAPER_RECORD_FILES[_key(name)]
    if records_dir is not None:
        folder = Path(records_dir)
        if not folder.is_dir():
            raise NotADirectoryError(f"records_dir {str(folder)!r} is not a folder")
        if (folder / fname).is_file():
            return folder / fname
    return paper_records_dir() / fname


def load_paper_record(name: str, records_dir: str | Path | None = None) -> GroundMotion:
    """One of the paper's three records, on its true time base.

    Parameters
    ----------
    name : str
        ``"el_centro"`` (El Centro 1940 N-S, dt 0.02 s), ``"kobe"`` (Kobe 1995 JMA N-S, dt 0.01 s)
        or ``"mexico"`` (Mexico City 1985 SCT1 E-W, dt 0.02 s), or the record's file name.
    records_dir : str or Path, optional
        A folder whose file of the same name replaces the shipped one (see the module docstring).

    Returns
    -------
    GroundMotion
        Acceleration [m/s^2], dt [s]; ``metadata`` holds the header and the ``records.json``
        fields (event, station, component, source, redistribution, ...), and ``file``.

    Examples
    --------
    >>> import fpb_env
    >>> gm = fpb_env.load_paper_record("kobe")
    >>> gm.dt, gm.n_samples, round(gm.pga_g, 3)
    (0.01, 4998, 0.833)
    """
    return load_record(paper_record_path(name, records_dir))
