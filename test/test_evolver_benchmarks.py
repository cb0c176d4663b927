"""The evolver's benchmarks run and report what they promise (tiny sizes)."""

import json

import pytest
import torch

import compare_hyperparams
import evolver_throughput


@pytest.fixture(autouse=True)
def restore_threads():
    before = torch.get_num_threads()
    yield
    torch.set_num_threads(before)


def test_throughput_reports_both_ways_and_their_ratio(tmp_path, monkeypatch):
    monkeypatch.setattr(evolver_throughput.lower, "compiled_iteration", evolver_throughput.lower.iteration)
    out = tmp_path / "throughput.json"
    code = evolver_throughput.main(["--candidates", "4", "--particles", "3", "--dims", "5", "--iterations", "3",
                                    "--threads", "1", "--json", str(out)])
    assert code == 0
    result = json.loads(out.read_text())
    assert {"candidates", "evals_per_s_batched", "evals_per_s_sequential", "speedup", "device"} <= set(result)
    assert result["candidates"] == 4 and result["eager_lfv_agree"]
    assert result["speedup"] == pytest.approx(result["evals_per_s_batched"] / result["evals_per_s_sequential"])


def test_throughput_on_ray_compares_each_worker_count_with_the_local_backend(tmp_path, capsys):
    out = tmp_path / "backends.json"
    code = evolver_throughput.main(["--backend", "ray", "--workers", "2", "--candidates", "4", "--particles", "3",
                                    "--dims", "5", "--iterations", "3", "--chunks", "2", "--rounds", "1",
                                    "--no-compile", "--device", "cpu", "--json", str(out)])
    assert code == 0
    printed = capsys.readouterr().out
    assert "ray/local" in printed and "ships" in printed and "model (not measured)" in printed
    (row,) = json.loads(out.read_text())["backend_rows"]
    assert row["workers"] == 2 and row["scores_agree"] and row["chunk_candidates"] == 2
    assert row["ray_over_local"] == pytest.approx(row["evals_per_s_ray"] / row["evals_per_s_local"])
    assert row["task_bytes"] > 0 and row["round_trip_ms"] > 0


def test_compare_prints_a_row_per_set(tmp_path, capsys):
    out = tmp_path / "compare.json"
    code = compare_hyperparams.main(["--sets", "paper_dtpso,paper_sepso_path", "--frames", "2", "--seeds", "5",
                                     "--no-compile", "--threads", "1", "--json", str(out)])
    assert code == 0
    assert "iter/frame" in capsys.readouterr().out
    rows = json.loads(out.read_text())
    assert [r["set"] for r in rows] == ["paper_dtpso", "paper_sepso_path"]
    assert all(r["frames"] == 2 and r["mean_length_m"] > 4.0 for r in rows)


def test_compare_refuses_a_missing_set(capsys):
    assert compare_hyperparams.main(["--sets", "no_such_set", "--frames", "1", "--no-compile"]) == 2
    assert "no_such_set" in capsys.readouterr().err
