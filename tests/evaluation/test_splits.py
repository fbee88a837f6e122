"""The tuning and test parts are pinned: subjects, seeds, and what each part holds on disk."""

from __future__ import annotations

import re
from collections import Counter

import pytest

from evaluation.splits import (
    SUBJECTS,
    TEST_SEEDS,
    TUNING_SEEDS,
    Dataset,
    Part,
    SplitError,
    part_of,
    seeds,
    tuning_seeds,
)


def numbered(prefix: str, first: int, last: int) -> set[str]:
    return {f"{prefix}{n:02d}" for n in range(first, last + 1)}


def test_subject_splits_are_exactly_these():
    assert SUBJECTS == {
        Dataset.MSR_ACTION3D: {Part.TUNING: {"s01", "s02"}, Part.TEST: {"s03", "s04", "s05"}},
        Dataset.MSRC12: {Part.TUNING: numbered("p", 1, 15), Part.TEST: numbered("p", 16, 30)},
        Dataset.UTKINECT: {Part.TUNING: numbered("s", 1, 5), Part.TEST: numbered("s", 6, 10)},
    }
    for parts in SUBJECTS.values():
        assert not parts[Part.TUNING] & parts[Part.TEST]


def test_a_subject_in_no_part_is_refused_and_labanotation_is_test_only():
    assert part_of(Dataset.MSRC12, "p15") is Part.TUNING
    assert part_of(Dataset.MSRC12, "p16") is Part.TEST
    assert part_of(Dataset.LABANOTATION, None) is Part.TEST
    with pytest.raises(SplitError, match="s06"):
        part_of(Dataset.MSR_ACTION3D, "s06")  # not in our copy: must be placed by an edit
    with pytest.raises(SplitError):
        part_of(Dataset.UTKINECT, None)


def test_seed_ranges_are_fixed_and_never_overlap():
    assert (TUNING_SEEDS.start, TUNING_SEEDS.stop) == (0, 1000)
    assert (TEST_SEEDS.start, TEST_SEEDS.stop) == (10_000, 11_000)
    assert not set(TUNING_SEEDS) & set(TEST_SEEDS)
    assert list(seeds(Part.TEST, 3)) == [10_000, 10_001, 10_002]
    with pytest.raises(SplitError, match="1000 seeds"):
        seeds(Part.TUNING, 1001)


def test_tuning_is_never_handed_a_test_seed():
    assert tuning_seeds(range(5)) == [0, 1, 2, 3, 4]
    with pytest.raises(SplitError, match="test seeds"):
        tuning_seeds([3, 10_000])
    with pytest.raises(SplitError, match="unassigned"):
        tuning_seeds([5000])
    with pytest.raises(SplitError):
        tuning_seeds(seeds(Part.TEST, 10))


def count_by_part(files, pattern: str, dataset: Dataset) -> Counter:
    found = (re.search(pattern, f.name) for f in files)
    return Counter(part_of(dataset, m.group(1)) for m in found if m)


def test_what_each_part_holds_on_disk(shared_data):
    msr = sorted((shared_data / "MSRAction3D").glob("a*_skeleton3D.txt"))
    circles = [f for f in msr if f.name.startswith("a09_")]
    assert count_by_part(circles, r"_(s\d+)_", Dataset.MSR_ACTION3D) == {
        Part.TUNING: 6,
        Part.TEST: 9,
    }
    assert count_by_part(msr, r"_(s\d+)_", Dataset.MSR_ACTION3D) == {
        Part.TUNING: 119,
        Part.TEST: 151,
    }
    msrc = sorted((shared_data / "MSRC12" / "data").glob("*.csv.xz"))
    assert count_by_part(msrc, r"_(p\d+)\.", Dataset.MSRC12) == {
        Part.TUNING: 178,
        Part.TEST: 178,
    }
    utk = sorted((shared_data / "UTKinect_Action3D" / "joints").glob("joints_*.txt"))
    assert count_by_part(utk, r"_(s\d+)_", Dataset.UTKINECT) == {Part.TUNING: 10, Part.TEST: 10}
