"""Published results a case can be compared with, by name (a case's ``reference:`` key).

Only a case that names a reference gets its numbers in summary.json and the reports;
the closed forms of :mod:`fem.closed_forms` are evaluated for every case. A reference is
a module with ``NAME`` (the case key's value), ``CITATION`` (how reports cite it),
``VALUES`` (the published results, with ``as_dict()`` for summary.json's ``paper`` key)
and ``design_differences(case)`` (where the case is not the published design).
"""

from __future__ import annotations

from types import ModuleType

from fem.references import paper_l35

REFERENCES: dict[str, ModuleType] = {paper_l35.NAME: paper_l35}
"""Registered references by the name a case file gives (``reference: paper-l35``)."""


def reference_of(case: object) -> ModuleType | None:
    """The reference module the case asks for, or None (no ``reference`` key).

    Read tolerantly (``getattr``) so that it works with case objects without the key.
    """
    name = getattr(case, "reference", None)
    return None if name is None else REFERENCES[name]
