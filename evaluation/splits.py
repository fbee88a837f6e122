"""The fixed tuning and test parts of every evaluation source: real data by subject, and the
people generator by seed.

A threshold is chosen on a tuning part and judged on a test part that never informed it
(style rule 14). The parts are fixed here, in code, and pinned by
``tests/evaluation/test_splits.py``, so they cannot drift with a file listing or a flag.

Real data (subjects as the importers name them)
-----------------------------------------------
* MSR Action3D: tuning s01-s02, test s03-s05 (the five subjects of ten that we have). Test
  keeps 9 of the 15 a09 circles (3 a subject), among them s05's small circles and s04's
  wide ones; tuning keeps 6.
* MSRC-12: tuning p01-p15, test p16-p30 (the split ``bench.false_command_bench`` chose the
  stream's gates on).
* UTKinect: tuning s01-s05, test s06-s10 (likewise).
* LabanotationSuite: test only. One performer, single takes: a check, never tuned on.

A subject not listed raises :class:`SplitError`: new data must be placed in a part by an edit
here, never by default.

Generator seeds
---------------
:func:`evaluation.people.mime_session` and :func:`~evaluation.people.everyday_session` seeds
``0-999`` are for tuning, ``10000-10999`` for testing. :func:`tuning_seeds` is the only way a
tuning loop should get seeds: it refuses any seed outside the tuning range.
"""

from __future__ import annotations

from collections.abc import Iterable
from enum import StrEnum


class SplitError(ValueError):
    """A subject or seed that is in no part, or in the part it must not be used for."""


class Part(StrEnum):
    """Which part of a source a recording or seed belongs to."""

    TUNING = "tuning"
    TEST = "test"


class Dataset(StrEnum):
    """The real datasets in ``../shared/data`` that the evaluation reads."""

    MSR_ACTION3D = "MSR Action3D"
    MSRC12 = "MSRC-12"
    UTKINECT = "UTKinect"
    LABANOTATION = "LabanotationSuite"


def _numbered(prefix: str, first: int, last: int) -> frozenset[str]:
    return frozenset(f"{prefix}{n:02d}" for n in range(first, last + 1))


SUBJECTS: dict[Dataset, dict[Part, frozenset[str]]] = {
    Dataset.MSR_ACTION3D: {Part.TUNING: _numbered("s", 1, 2), Part.TEST: _numbered("s", 3, 5)},
    Dataset.MSRC12: {Part.TUNING: _numbered("p", 1, 15), Part.TEST: _numbered("p", 16, 30)},
    Dataset.UTKINECT: {Part.TUNING: _numbered("s", 1, 5), Part.TEST: _numbered("s", 6, 10)},
}
"""Dataset -> part -> subjects. LabanotationSuite has no subjects: see :func:`part_of`."""

TUNING_SEEDS = range(0, 1000)
"""Generator seeds that tuning may use."""

TEST_SEEDS = range(10_000, 11_000)
"""Generator seeds that only the reported evaluation uses; no threshold may see them."""


def part_of(dataset: Dataset, subject: str | None) -> Part:
    """The part a recording of ``subject`` in ``dataset`` belongs to.

    LabanotationSuite takes (no subject) are always test. Raises :class:`SplitError` for a
    subject the split does not list.
    """
    if dataset is Dataset.LABANOTATION:
        return Part.TEST
    for part, subjects in SUBJECTS[dataset].items():
        if subject in subjects:
            return part
    raise SplitError(
        f"{dataset.value} subject {subject!r} is in neither part; add it to "
        "evaluation.splits.SUBJECTS before using it"
    )


def seeds(part: Part, count: int) -> range:
    """The first ``count`` generator seeds of a part; more than the part holds is an error."""
    whole = TUNING_SEEDS if part is Part.TUNING else TEST_SEEDS
    if not 0 <= count <= len(whole):
        raise SplitError(f"the {part.value} part has {len(whole)} seeds, {count} were asked for")
    return whole[:count]


def tuning_seeds(candidates: Iterable[int]) -> list[int]:
    """Hand ``candidates`` to a tuning function, refusing every seed outside the tuning range.

    Raises
    ------
    SplitError
        If any seed is a test seed (or in no range): a threshold must never see them.
    """
    chosen = [int(seed) for seed in candidates]
    outside = [seed for seed in chosen if seed not in TUNING_SEEDS]
    if outside:
        kind = "test" if any(seed in TEST_SEEDS for seed in outside) else "unassigned"
        raise SplitError(
            f"seeds {outside[:5]} are {kind} seeds; tuning may use only "
            f"{TUNING_SEEDS.start}-{TUNING_SEEDS.stop - 1}"
        )
    return chosen
