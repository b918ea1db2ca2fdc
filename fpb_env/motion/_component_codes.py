"""The component code at the end of a horizontal record file's name (``_000``, ``-N``, ``FN``,
``H1``, ``-L``, ``01a``): which recording a file belongs to and which of its two components it is.

Used by :func:`fpb_env.motion.pair_loading.load_pairs` to pair the files of a folder and by
:meth:`fpb_env.motion.pairs.GroundMotionPair.from_motions` to name a pair after its recording.
Azimuths [deg] clockwise from north.
"""

from __future__ import annotations

import re
from pathlib import Path

__all__ = ["CODES_HINT", "component_code"]

# (family, pattern of the code at the end of the stem, code -> (order, azimuth [deg] or None))
_FAMILIES = (
    ("fn/fp", re.compile(r"(FN|FP)$", re.I), {"FN": (0, None), "FP": (1, None)}),
    ("h1/h2", re.compile(r"(H1|H2|HN1|HN2|HNN|HNE|HLN|HLE)$", re.I),
     {"H1": (0, None), "H2": (1, None), "HN1": (0, None), "HN2": (1, None), "HNN": (0, 0.0), "HNE": (1, 90.0),
      "HLN": (0, 0.0), "HLE": (1, 90.0)}),
    ("azimuth", re.compile(r"(?<!\d)(\d{3})$"), None),
    ("compass", re.compile(r"(?<=[-_.])(NS|EW|SN|WE|N|E|S|W)$", re.I),
     {"N": (0, 0.0), "NS": (0, 0.0), "SN": (0, 180.0), "S": (0, 180.0), "E": (1, 90.0), "EW": (1, 90.0),
      "WE": (1, 270.0), "W": (1, 270.0)}),
    ("l/t", re.compile(r"(?<=[-_.])(L|T)$", re.I), {"L": (0, None), "T": (1, None)}),
    ("a/b", re.compile(r"(?<=\d)(a|b)$"), {"a": (0, None), "b": (1, None)}),
)  # fmt: skip
CODES_HINT = "..._000/..._090, ...-N/...-E, ...FN/...FP, ...H1/...H2, ...-L/...-T or ...01a/...01b"


def component_code(path: str | Path) -> tuple[str, str, int, float | None] | None:
    """The component code of a horizontal record file, or None if its stem ends in none.

    Returns
    -------
    (recording, family, order, azimuth_deg) or None
        The stem without the code (and trailing separators), the code's family (``"azimuth"``,
        ``"compass"``, ``"fn/fp"``, ``"h1/h2"``, ``"l/t"``, ``"a/b"``), its place in the pair (0 =
        h1, 1 = h2; for azimuths the rank is decided by the partner) and the sensor azimuth [deg]
        where the code gives it.
    """
    stem = Path(path).stem
    for family, pattern, codes in _FAMILIES:
        m = pattern.search(stem)
        if not m:
            continue
        base = stem[: m.start()].rstrip("-_. ")
        if not base:
            continue
        if codes is None:  # a 3-digit azimuth
            az = float(m.group(1))
            return base, family, int(az), az % 360.0
        key = m.group(1) if family == "a/b" else m.group(1).upper()
        order, az = codes[key]
        return base, family, order, az
    return None
