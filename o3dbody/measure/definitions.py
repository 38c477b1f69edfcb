"""The measurement table: ISO 8559-1 clause, wording and o3dbody's rule of
every measurement, read from ``definitions.json`` (data, not code).

Bilateral entries expand to ``<name>_left`` and ``<name>_right``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Definition", "DEFINITIONS", "NAMES", "STANDARD", "CLAUSE_NOTE", "KINDS", "ACCURACY",
           "ACCURACY_BASIS"]

#: Measurement kinds and the power of length their value has.
KINDS = {"height": 1, "girth": 1, "length": 1, "area": 2, "volume": 3}


@dataclass(frozen=True)
class Definition:
    """One measurement of the table.

    Attributes
    ----------
    name : str
        body.json / CSV name (``_left`` / ``_right`` for a bilateral one).
    base : str
        The table's name (without the side).
    side : str or None
        'left', 'right' or None.
    kind : {'height', 'girth', 'length', 'area', 'volume'}
    clause : str
        ISO 8559-1:2017 clause ('-' for measurements outside it).
    iso : str
        ISO's term.
    wording : str
        What ISO measures (our paraphrase).
    rule : str
        How o3dbody takes it (levels in fractions of ``T`` and ``h``).
    method : {'section', 'surface path', 'skeleton', 'surface'}
    uses : tuple of str
        Landmark / joint groups its level depends on.
    """

    name: str
    base: str
    side: str | None
    kind: str
    clause: str
    iso: str
    wording: str
    rule: str
    method: str
    uses: tuple

    @property
    def power(self) -> int:
        """Power of length (1, 2 for an area, 3 for a volume)."""
        return KINDS[self.kind]

    def to_json(self) -> dict:
        """The ``definition`` entry of body.json's measurement_details."""
        return {"standard": "ISO 8559-1:2017", "clause": self.clause, "term": self.iso,
                "wording": self.wording, "rule": self.rule}


def _load() -> tuple[dict, tuple]:
    doc = json.loads((Path(__file__).with_name("definitions.json")).read_text())
    out = []
    for e in doc["measurements"]:
        sides = ("left", "right") if e.get("bilateral") else (None,)
        for s in sides:
            out.append(Definition(name=e["name"] + (f"_{s}" if s else ""), base=e["name"], side=s,
                                  kind=e["kind"], clause=e["clause"], iso=e["iso"],
                                  wording=e["wording"], rule=e["rule"], method=e["method"],
                                  uses=tuple(e["uses"])))
    return doc, tuple(out)


_DOC, _DEFS = _load()

#: The standard's title and the caveat on the clause numbers.
STANDARD: str = _DOC["standard"]
CLAUSE_NOTE: str = _DOC["clause_note"]

#: name -> Definition, in the table's (and the CSV's) stable order.
DEFINITIONS: dict[str, Definition] = {d.name: d for d in _DEFS}

#: Every measurement name in order.
NAMES: tuple = tuple(DEFINITIONS)


def _load_accuracy() -> tuple[dict, str]:
    path = Path(__file__).with_name("accuracy.json")
    if not path.exists():
        return {}, ""
    doc = json.loads(path.read_text())
    return doc["measurements"], doc["basis"]


#: Measured accuracy per measurement and surface, from the benchmark
#: (``python -m benchmarks.bench_measure --set all --write-accuracy``):
#: name -> {'mesh' | 'points': {'median', 'p90' (mm; % for area and
#: volume), 'runs'}}; what it was measured on is :data:`ACCURACY_BASIS`.
ACCURACY, ACCURACY_BASIS = _load_accuracy()
