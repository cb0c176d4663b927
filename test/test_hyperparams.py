"""Hyper-parameter files: the shipped ones are the paper's tables, bad ones say what is wrong."""

from pathlib import Path

import numpy as np
import pytest

from sepso_planner.engine import hyperparams
from sepso_planner.engine.hyperparams import COLUMNS, HyperParams

SHIPPED = Path(__file__).resolve().parents[1] / "config" / "hyperparams"

# Transcribed from the paper's appendix: c1, c2, c3, w_init, w_end, v_limit per group.
HYPER8 = [
    [2, 1, 1, 0.4, 0.2, 0.2],
    [1, 1, 2, 0.7, 0.3, 0.1],
    [2, 2, 1, 0.8, 0.1, 0.6],
    [2, 2, 1, 0.8, 0.6, 0.4],
    [2, 1, 2, 0.2, 0.1, 0.3],
    [2, 1, 2, 0.9, 0.5, 0.5],
    [1, 2, 2, 0.4, 0.1, 0.8],
    [1, 2, 2, 0.9, 0.3, 0.3],
]
HYPER8PATH = [
    [1.53, 1.29, 1.34, 0.48, 0.19, 0.35],
    [1.72, 1.53, 1.34, 0.73, 0.28, 0.32],
    [1.34, 1.42, 1.33, 0.48, 0.21, 0.62],
    [1.76, 1.60, 1.21, 0.47, 0.30, 0.63],
    [1.68, 1.27, 1.25, 0.73, 0.36, 0.41],
    [1.66, 1.54, 1.54, 0.39, 0.16, 0.45],
    [1.57, 1.48, 1.75, 0.56, 0.34, 0.38],
    [1.31, 1.71, 1.23, 0.36, 0.25, 0.50],
]
HYPER1 = [[2, 2, 0, 0.9, 0.4, 0.5]]  # standard PSO has no team term


@pytest.mark.parametrize(
    "name, table",
    [("paper_dtpso", HYPER8), ("paper_sepso_path", HYPER8PATH), ("paper_pso", HYPER1)],
)
def test_shipped_files_are_the_papers_tables(name, table):
    hp = hyperparams.load(SHIPPED / f"{name}.yaml")
    np.testing.assert_array_equal(hp.table, np.array(table, dtype=float))
    assert hp.metadata["name"] == name


def test_shipped_lookup_finds_the_source_tree_files():
    assert hyperparams.shipped("paper_dtpso").read_text() == (SHIPPED / "paper_dtpso.yaml").read_text()
    with pytest.raises(FileNotFoundError, match="no_such_set"):
        hyperparams.shipped("no_such_set")


def test_columns_are_read_by_name():
    hp = hyperparams.load(SHIPPED / "paper_dtpso.yaml")
    assert hp.groups == 8
    assert hp.column("c3").tolist() == [1, 2, 1, 1, 2, 2, 2, 2]
    assert hp.column("v_limit")[6] == 0.8


def test_save_then_load_keeps_table_and_metadata(tmp_path):
    rng = np.random.default_rng(3)
    table = rng.uniform(0.0, 1.0, size=(5, len(COLUMNS))) + [0, 0, 0, 0, 0, 1e-3]
    original = HyperParams(table, {"name": "evolved", "evolutions": 500, "note": "from a unit test"})
    path = hyperparams.save(original, tmp_path / "nested" / "evolved.yaml")
    loaded = hyperparams.load(path)
    np.testing.assert_array_equal(loaded.table, original.table)
    assert loaded.metadata == original.metadata


def test_group_count_other_than_expected_is_explained():
    path = SHIPPED / "paper_pso.yaml"
    with pytest.raises(ValueError) as err:
        hyperparams.load(path, expect_groups=8)
    message = str(err.value)
    assert str(path) in message and "has 1 groups" in message and "configured for 8" in message


def test_expected_group_count_is_accepted():
    assert hyperparams.load(SHIPPED / "paper_dtpso.yaml", expect_groups=8).groups == 8


ROW = "{c1: 2.0, c2: 1.0, c3: 1.0, w_init: 0.4, w_end: 0.2, v_limit: 0.2}"


def document(groups=f"[{ROW}]", version="1", key="sepso_hyperparams"):
    return f"{key}:\n  version: {version}\n  metadata: {{name: t}}\n  groups: {groups}\n"


@pytest.mark.parametrize(
    "text, problem",
    [
        ("sepso_hyperparams: [unclosed\n  : :", "cannot read"),
        ("- just\n- a list\n", "no top-level 'sepso_hyperparams'"),
        (document(key="hyperparams"), "no top-level 'sepso_hyperparams'"),
        (document(version="2"), "unsupported version 2"),
        (document(groups="[]"), "non-empty list"),
        (document(groups="[{c1: 2.0, c2: 1.0, c3: 1.0, w_init: 0.4, w_end: 0.2}]"), "missing v_limit"),
        (document(groups=f"[{ROW[:-1]}, c4: 1.0}}]"), "unknown key(s) c4"),
        (document(groups=ROW.replace("c2: 1.0", "c2: fast").join("[]")), "expected a number, got 'fast'"),
        (document(groups=ROW.replace("v_limit: 0.2", "v_limit: 1.5").join("[]")), "v_limit: 1.5 outside"),
        (document(groups=ROW.replace("v_limit: 0.2", "v_limit: 0.0").join("[]")), "v_limit: 0.0 outside"),
        (document(groups=ROW.replace("w_end: 0.2", "w_end: .nan").join("[]")), "w_end: non-finite"),
    ],
    ids=[
        "not-yaml", "not-a-mapping", "wrong-top-level-key", "wrong-version", "no-groups", "missing-column",
        "unknown-column", "non-numeric", "v-limit-too-large", "v-limit-zero", "nan",
    ],
)
def test_malformed_file_is_rejected_naming_the_file_and_the_problem(tmp_path, text, problem):
    path = tmp_path / "broken.yaml"
    path.write_text(text)
    with pytest.raises(ValueError) as err:
        hyperparams.load(path)
    assert str(path) in str(err.value) and problem in str(err.value)


def test_missing_file_is_a_value_error_naming_it(tmp_path):
    path = tmp_path / "absent.yaml"
    with pytest.raises(ValueError, match="absent.yaml"):
        hyperparams.load(path)


def test_bad_row_in_the_second_group_names_that_group(tmp_path):
    path = tmp_path / "two.yaml"
    path.write_text(document(groups=f"[{ROW}, {ROW.replace('c1: 2.0', 'c1: -1.0')}]"))
    with pytest.raises(ValueError, match="group 2: c1: -1.0 outside"):
        hyperparams.load(path)
