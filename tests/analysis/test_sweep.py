"""Sweeps against scenarios run one by one, and on a Dask LocalCluster."""

import json
import subprocess
import sys

import numpy as np
import pytest

import fullcar
from fullcar.analysis import sweep as sweep_module
from fullcar.analysis.sweep import grid_points, sweep
from fullcar.simulation import simulate_reduced


def test_rows_match_scenarios_run_one_by_one():
    base = fullcar.Scenario()
    grid = {"pressure_FL": [1.5, 2.3, 3.0], "speed_kmh": [10.0, 25.0]}
    table = sweep(base, grid, duration=4.0, chunk_size=2)
    assert list(table["pressure_FL"]) == [1.5, 1.5, 2.3, 2.3, 3.0, 3.0]
    e_base = fullcar.signal_energy(fullcar.simulate(base, duration=4.0,
                                                    outputs=["body_acc_FL"])["body_acc_FL"],
                                   1000.0)[0]
    for _, row in table.iterrows():
        sc = base.with_(pressures=(row.pressure_FL, 2.3, 2.3, 2.3), speed_kmh=row.speed_kmh)
        r = fullcar.simulate(sc, duration=4.0, outputs=["body_acc_FL"])
        y = r["body_acc_FL"][0]
        e = fullcar.signal_energy(y, r.fs)
        assert row.energy == pytest.approx(e, rel=1e-10)
        assert row.delta_pct == pytest.approx(100 * (e / e_base - 1), rel=1e-9)
        # Every column is the analysis of the same scenario, to rounding (one place each).
        assert row.peak == pytest.approx(np.abs(y).max(), rel=1e-12)
        assert row.rms == pytest.approx(np.sqrt(np.mean(y ** 2)), rel=1e-12)
        assert row.energy_low == pytest.approx(
            fullcar.signal_energy(y, r.fs, band=(0.0, 5.0)), rel=1e-9)
        rows = fullcar.energy_table(y[None], r.fs, ["x"], low_band_hz=5.0)
        assert row.energy_low == pytest.approx(rows[0]["energy_low"], rel=1e-9)
        assert row.iso_aw == pytest.approx(fullcar.ride_comfort(y, r.fs).a_w, rel=1e-9)
        assert row.lift_off == bool(r.lifted[0])
        for j, corner in enumerate(fullcar.CORNERS):
            assert getattr(row, f"airborne_s_{corner}") == pytest.approx(r.airborne_s[0, j],
                                                                          abs=1e-12)
    at_base = table[(table.pressure_FL == 2.3)]
    assert at_base.shape[0] == 2


def test_bump_grid_and_random_samples():
    base = fullcar.Scenario(road=fullcar.Bump(height=0.02), contact="linear")
    t = sweep(base, {"bump_height": [0.01, 0.02, 0.04]}, duration=3.0)
    # Linear model: energy scales with the square of the bump height.
    np.testing.assert_allclose(t.energy / t.energy[1], [0.25, 1.0, 4.0], rtol=1e-9)
    assert t.delta_pct[1] == pytest.approx(0.0, abs=1e-9)
    pts = grid_points({"pressure_FL": [1.0, 3.0], "speed_kmh": [5, 40]}, samples=50, seed=4)
    assert len(pts) == 50 and all(1.0 <= p["pressure_FL"] <= 3.0 for p in pts)
    assert pts == grid_points({"pressure_FL": [1.0, 3.0], "speed_kmh": [5, 40]}, samples=50,
                              seed=4)


@pytest.mark.parametrize("grid, words", [
    ({"pressure_XX": [1.0]}, "unknown grid name"), ({}, "empty"),
    ({"pressure_FL": []}, "finite values"), ({"pressure_FL": [0.0]}, "tyre pressure"),
])
def test_sweep_validation(grid, words):
    with pytest.raises(ValueError, match=words):
        sweep(fullcar.Scenario(), grid, duration=1.0)


def test_bump_names_need_a_bump():
    base = fullcar.Scenario(road=fullcar.Profile((0, 1), (0, 0.01)))
    with pytest.raises(ValueError, match="needs a Bump"):
        sweep(base, {"bump_height": [0.01]}, duration=1.0)


def test_dask_local_cluster_gives_identical_results():
    distributed = pytest.importorskip("distributed")
    base = fullcar.Scenario()
    grid = {"pressure_FL": np.linspace(1.2, 3.0, 6), "pressure_FR": [1.5, 2.3]}
    local = sweep(base, grid, duration=3.0, chunk_size=4)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = sweep(base, grid, duration=3.0, chunk_size=4, client=client)
    assert remote.equals(local)


def test_reduced_chunks_are_simulate_s_rows():
    base = fullcar.Scenario()
    scenarios = [base.with_(pressures=(p, 2.3, 2.3, 2.3)) for p in (1.2, 1.8, 2.3, 3.0, 1.5)]
    whole = fullcar.simulate(scenarios, duration=3.0, outputs=["body_acc_FL", "body_acc_RL"])
    parts, stats = simulate_reduced(scenarios, lambda y: y.copy(), fs=1000.0, duration=3.0,
                                    outputs=["body_acc_FL", "body_acc_RL"], chunk_size=2)
    assert [p.shape[0] for p in parts] == [2, 2, 1]
    y = np.concatenate(parts)
    np.testing.assert_array_equal(y[:, 0], whole["body_acc_FL"])
    np.testing.assert_array_equal(y[:, 1], whole["body_acc_RL"])
    for key in ("min_tyre_load", "airborne_s", "lift_offs", "stop_hits"):
        np.testing.assert_array_equal(stats[key], getattr(whole, key))


def test_one_thread_or_several_give_the_same_table():
    base = fullcar.Scenario()
    grid = {"pressure_FL": [1.2, 3.0], "pressure_RR": [1.2, 3.0]}
    one = sweep(base, grid, samples=9, duration=3.0, chunk_size=2, workers=1)
    assert one.equals(sweep(base, grid, samples=9, duration=3.0, chunk_size=2, workers=3))


def test_dask_process_workers_are_readied_and_agree(monkeypatch):
    distributed = pytest.importorskip("distributed")
    base = fullcar.Scenario()
    grid = {"pressure_FL": [1.5, 2.7]}
    local = sweep(base, grid, duration=2.0, chunk_size=1)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = sweep(base, grid, duration=2.0, chunk_size=1, client=client)
        readied = client.run(lambda: sorted(sweep_module._WARM))
    assert remote.equals(local)
    assert list(readied.values()) == [[(1000.0, 2001, 5.0)]]
    # The heap is kept only where Dask's nanny fixed glibc's thresholds.
    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    assert sweep_module._keep_heap() is False


def test_cli_sweep_writes_csv(tmp_path):
    cfg = tmp_path / "sweep.json"
    cfg.write_text(json.dumps({"base": {"speed_kmh": 15, "bump": {"height": 0.03}},
                               "grid": {"pressure_FL": {"start": 1.5, "stop": 2.3, "num": 3}},
                               "duration": 3.0}))
    out = tmp_path / "results.csv"
    done = subprocess.run([sys.executable, "-m", "fullcar", "sweep", str(cfg), "-o", str(out)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    lines = out.read_text().splitlines()
    assert lines[0].startswith("pressure_FL,energy,delta_pct") and len(lines) == 4
    assert "3/3" in done.stderr
    bad = tmp_path / "bad.json"
    bad.write_text('{"grid": {"pressure_ZZ": [1]}}')
    done = subprocess.run([sys.executable, "-m", "fullcar", "sweep", str(bad), "-o",
                           str(tmp_path / "bad.csv")], capture_output=True, text=True)
    assert done.returncode == 2 and "pressure_ZZ" in done.stderr


@pytest.mark.parametrize("grid", [{"pressure_FL": [1.2, 3.0], "pressure_RR": [1.5, 2.5]},
                                  {"pressure_FR": [1.2, 3.0], "speed_kmh": [8.0, 40.0]},
                                  {"bump_height": [0.02, 0.08]}])
def test_chunk_scenarios_equal_those_made_one_by_one(grid):
    # The chunk's scenarios are validated together; each equals the one _apply makes.
    base = fullcar.Scenario(speed_kmh=15)
    points = grid_points(grid, samples=40, seed=5)
    made = sweep_module._scenarios(base, points)
    one_by_one = [sweep_module._apply(base, p) for p in points]
    assert made == one_by_one
    for a, b in zip(made, one_by_one):
        assert np.array_equal(a.tyre_stiffness, b.tyre_stiffness)
        assert type(a.speed_kmh) is type(b.speed_kmh)


def test_chunk_scenarios_refuse_what_a_scenario_refuses():
    with pytest.raises(fullcar.FullCarInputError, match="pressures\\[FR\\]"):
        sweep_module._scenarios(fullcar.Scenario(), [{"pressure_FR": 2.0}, {"pressure_FR": 6.5}])
    with pytest.raises(fullcar.FullCarInputError, match="speed_kmh"):
        sweep_module._scenarios(fullcar.Scenario(), [{"speed_kmh": 0.0}])


@pytest.mark.parametrize("n, fs", [(10001, 1000.0), (4001, 1000.0), (601, 200.0), (3, 200.0),
                                   (100001, 1000.0)])
def test_metric_fft_length_pads_enough_for_both_measures(n, fs):
    from fullcar.analysis.comfort import wk_fft_length
    from fullcar.analysis.metrics import band_fft_length
    length = sweep_module.metric_fft_length(n, fs)
    assert length >= n + int(20 * fs) + 1 and length >= 2 * n - 1
    assert length <= max(wk_fft_length(n, fs), band_fft_length(n)) * 2
    odd = length
    while odd % 2 == 0:
        odd //= 2
    assert odd in (1, 3, 5, 9, 15)


def test_metrics_at_the_sweep_s_length_equal_the_analysis_functions():
    # The sweep's transform length is not ride_comfort's power of two: the same a_w and band
    # energy to rounding.
    r = fullcar.simulate([fullcar.Scenario(pressures=(p, 2.3, 2.3, 2.3)) for p in (1.5, 2.3)],
                         duration=6.0, outputs=["body_acc_FL"])
    y = r["body_acc_FL"]
    m = sweep_module._metrics(y, r.fs, 5.0)
    assert m["iso_aw"] == pytest.approx(fullcar.ride_comfort(y, r.fs).a_w, rel=1e-13)
    low = fullcar.signal_energy(y, r.fs, band=(0.0, 5.0))
    assert m["energy_low"] == pytest.approx(low, rel=1e-13)


def test_metrics_of_every_block_are_its_own_rows():
    # The records go through one zero-padded buffer, block after block (METRIC_ROWS rows):
    # every row of a full block and of the partial one after it is its own record's analysis,
    # whether the rows are strided (a sub-chunk's outputs) or contiguous.
    n_rows = sweep_module.METRIC_ROWS + 3
    r = fullcar.simulate([fullcar.Scenario(pressures=(p, 3.3 - p, 2.3, 2.3))
                          for p in np.linspace(1.2, 3.0, n_rows)], duration=3.0,
                         outputs=["body_acc_FL", "body_acc_RL"])
    y = np.stack([r["body_acc_FL"], r["body_acc_RL"]], axis=1)[:, 1]   # strided rows
    m = sweep_module._metrics(y, r.fs, 5.0)
    alone = sweep_module._metrics(np.ascontiguousarray(y[::-1]), r.fs, 5.0)
    for key in m:
        np.testing.assert_array_equal(m[key], alone[key][::-1])
    np.testing.assert_allclose(m["iso_aw"], fullcar.ride_comfort(y, r.fs).a_w, rtol=1e-13)
    np.testing.assert_allclose(m["energy_low"], fullcar.signal_energy(y, r.fs, band=(0.0, 5.0)),
                               rtol=1e-13)
    np.testing.assert_allclose(m["energy"], fullcar.signal_energy(y, r.fs), rtol=1e-13)
    np.testing.assert_array_equal(m["peak"], np.abs(y).max(axis=1))
    np.testing.assert_allclose(m["rms"], np.sqrt(np.mean(y ** 2, axis=1)), rtol=1e-14)


def test_the_thread_s_padded_buffer_carries_nothing_from_one_call_to_the_next():
    # Each thread keeps its zero-padded buffer between calls (its tail is never written):
    # records of another length at the same transform length, of larger values, before, leave
    # nothing in it: the metrics equal, bit for bit, those of a thread with a new buffer.
    # 4001 and 3990 samples at 1 kHz share the transform length.
    import threading
    assert sweep_module.metric_fft_length(4001, 1000.0) == \
        sweep_module.metric_fft_length(3990, 1000.0)
    rng = np.random.default_rng(5)
    big = 1e3 * rng.standard_normal((sweep_module.METRIC_ROWS, 4001))
    y = rng.standard_normal((sweep_module.METRIC_ROWS, 3990))
    fresh: dict = {}
    worker = threading.Thread(target=lambda: fresh.update(sweep_module._metrics(y, 1e3, 5.0)))
    worker.start()
    worker.join()
    sweep_module._metrics(big, 1000.0, 5.0)
    m = sweep_module._metrics(y, 1000.0, 5.0)
    for key in m:
        np.testing.assert_array_equal(m[key], fresh[key])


@pytest.mark.parametrize("n, n_t", [(250, 10001), (260, 10001), (2, 10001), (250, 100001),
                                    (1, 3), (40, 10001), (7, 10**7)])
def test_sub_chunks_are_no_more_than_simulate_s_and_near_its_size(n, n_t):
    size = sweep_module.sub_chunk_size(n, n_t)
    m = fullcar.simulation.default_chunk_size(n_t)
    k = max(1, round(n / m))
    pieces = [min(size, n - lo) for lo in range(0, n, size)]
    assert len(pieces) <= min(k, -(-n // m))           # never more than simulate's own split
    assert size <= m + m / (2 * k) + 1                 # and near its size
    assert sweep_module.sub_chunk_size(250, 10001) == 32      # 7 of 32 and 26, not 8 of 31 and 2


def test_a_chunk_in_sub_chunks_gives_each_scenario_s_own_row(monkeypatch):
    # Sub-chunks of 10, 10 and 9 (simulate's size lowered to 10; each more than
    # road_inputs.CACHED_SCENARIOS): every row is still its own scenario's.
    monkeypatch.setattr(sweep_module, "default_chunk_size", lambda n_t: 10)
    base = fullcar.Scenario()
    table = sweep(base, {"pressure_FL": np.linspace(1.2, 3.0, 29)}, duration=2.0)
    r = fullcar.simulate([base.with_(pressures=(p, 2.3, 2.3, 2.3)) for p in table.pressure_FL],
                         duration=2.0, outputs=["body_acc_FL"])
    m = sweep_module._metrics(r["body_acc_FL"], r.fs, 5.0)
    for key in ("energy", "energy_low", "peak", "rms", "iso_aw"):
        np.testing.assert_allclose(table[key], m[key], rtol=1e-12)
    np.testing.assert_array_equal(table.airborne_s_FL, r.airborne_s[:, 0])


def test_a_pressure_grid_s_road_inputs_are_evaluated_once_for_the_whole_sweep(monkeypatch):
    # Every scenario of a pressure grid has the same road input: the sweep's one memo serves
    # all its chunks (3 of 50 here, each in sub-chunks of 20, 20 and 10). Before, each chunk
    # evaluated it again, and each change of sub-chunk size: 6 times.
    from fullcar.solver import road_inputs
    base = fullcar.Scenario()
    fullcar.simulate(base, duration=2.0, outputs=["body_acc_FL"])   # the base run's, cached
    calls = []
    real = road_inputs.wheel_inputs

    def counted(roads, *args):
        calls.append(len(roads))
        return real(roads, *args)

    monkeypatch.setattr(road_inputs, "wheel_inputs", counted)
    monkeypatch.setattr(sweep_module, "default_chunk_size", lambda n_t: 20)
    grid = {"pressure_FL": np.linspace(1.2, 3.0, 15), "pressure_FR": np.linspace(1.2, 3.0, 10)}
    table = sweep(base, grid, duration=2.0, chunk_size=50, workers=1)
    assert calls == [1]   # the one distinct input, once
    r = fullcar.simulate([base.with_(pressures=(a, b, 2.3, 2.3))
                          for a, b in zip(table.pressure_FL, table.pressure_FR)],
                         duration=2.0, outputs=["body_acc_FL"])
    np.testing.assert_allclose(table.energy, sweep_module._metrics(r["body_acc_FL"], r.fs,
                                                                   5.0)["energy"], rtol=1e-12)
