"""Benchmark-function runs (the paper's Tables BFs, standard_bf, large_bf) produce their table."""

import json

import pytest
import torch

import benchmark_functions as bf


@pytest.fixture(autouse=True)
def restore_threads():
    before = torch.get_num_threads()
    yield
    torch.set_num_threads(before)


def test_a_short_run_prints_a_row_per_function_and_algorithm(tmp_path, capsys):
    out = tmp_path / "rows.json"
    code = bf.main(["--functions", "sphere,griewank", "--algorithms", "PSO,DPPSO,DTPSO", "--trials", "3",
                    "--dppso-trials", "1", "--iterations", "4", "--threads", "1", "--json", str(out)])
    assert code == 0
    table = capsys.readouterr().out
    assert "geomean" in table and "s/1400 it" in table
    rows = json.loads(out.read_text())
    assert [(r["function"], r["algorithm"]) for r in rows] == [
        (f, a) for f in ("sphere", "griewank") for a in ("PSO", "DPPSO", "DTPSO")]
    for r in rows:
        assert r["min"] * (1 - 1e-9) <= r["geomean"] <= r["max"] * (1 + 1e-9) and r["seconds_total"] > 0
    assert {r["trials"] for r in rows if r["algorithm"] == "DPPSO"} == {1}


def test_per_particle_dppso_matches_the_tensor_swarm_on_the_same_draws():
    problem = bf.problems.benchmark("rastrigin", dims=4)
    table = bf.table_for("DTPSO", "rastrigin")
    tensor = bf.run_tensor(problem, table, 3, 1, 6, torch.Generator().manual_seed(2), False)[0][0]
    per_particle = bf.run_per_particle(problem, table, 3, 6, torch.Generator().manual_seed(2))
    assert per_particle == pytest.approx(float(tensor), rel=1e-4)


def test_large_mode_drops_dppso_and_uses_the_papers_sizes():
    args = bf.parse_args(["--large", "--trials", "1"])
    assert (args.dims, args.particles) == (1024, 16384) and "DPPSO" not in args.algorithm_list


def test_unknown_names_are_refused(capsys):
    with pytest.raises(SystemExit) as exc:
        bf.parse_args(["--functions", "ackley"])
    assert exc.value.code == 2 and "ackley" in capsys.readouterr().err
