"""The ``step`` program of ``encodings/fast.lp`` and its per-attempt copies.

Each attempt ``n`` grounds its own copy of the step program, in which the attempt's predicates
are renamed ``p_n``: those the program defines (:data:`RULE_PREDICATES`) and those of the
attempt's facts (:data:`FACT_PREDICATES`). Grounding an attempt builds the grounder's indices of
its body predicates; under shared names these would span the atoms of every earlier attempt of
the run, and a small window grounded after a few full ones would cost as much as they did. The
copy shows its plan as ``at/5``. The renamed predicates have no stage and attempt arguments:
their names say both. A test checks the two lists against the program's rule heads
and bodies (``tests/test_fast_program.py``), so that a new predicate cannot be forgotten.
"""

from __future__ import annotations

import re
from functools import cache
from importlib.resources import files

ENCODING_PACKAGE = "dmapf.asp.encodings"
ENCODING_FILE = "fast.lp"
STEP_HEADER = "#program step(s,a,h)."

FACT_PREDICATES = ("delay", "narrowed", "keep", "span")  # the attempt's facts (facts.attempt_facts)
RULE_PREDICATES = ("end", "cell", "spanned", "at", "go", "oc", "vt", "sw", "ev", "reached", "done")
ATTEMPT_PREDICATES = (*FACT_PREDICATES, *RULE_PREDICATES)
_ATTEMPT_NAME = re.compile(r"\b(" + "|".join(ATTEMPT_PREDICATES) + r")\(")


def renamed(predicate: str, attempt: int) -> str:
    """The name of ``predicate`` in the copy of attempt ``attempt``."""
    return f"{predicate}_{attempt}"


def encoding_text() -> str:
    return files(ENCODING_PACKAGE).joinpath(ENCODING_FILE).read_text(encoding="utf-8")


@cache
def step_program() -> str:
    """The text of the step program, without its ``#program`` line."""
    return encoding_text().split(STEP_HEADER)[1]


def renamed_text(text: str, attempt: int) -> str:
    """``text`` (a part of the encoding) reading and defining attempt ``attempt``'s predicates."""
    return _ATTEMPT_NAME.sub(lambda m: renamed(m.group(1), attempt) + "(", text)


def step_copy(attempt: int) -> str:
    """The step program with attempt ``attempt``'s own predicate names; its plan is shown as at/5."""
    body = renamed_text(step_program(), attempt)
    at = renamed("at", attempt)
    return f"{body}\n#show at(s,a,A,N,T) : {at}(A,N,T).\n"
