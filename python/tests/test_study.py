"""Studies from Python (issue 14): a Dask LocalCluster with two worker processes gives the
same table as `tankdyn study run` on the same study file, to the byte; errors located."""

from __future__ import annotations

import distributed  # .ci/run installs dask[distributed]; absent, this test fails
import pandas as pd
import pytest

import tankdyn as td

# 3 damper factors x 2 road seeds: 6 ride cases of 3 s
SMALL = """
scenario = "t72_class_d_20kmh"
set = ["duration=3"]

[[parameter]]
path = "vehicle.suspension.station[*].damper.rotary"
values = ["x0.5", "x1", "x2"]

[monte_carlo]
seeds = 2
first = 5

[metrics]
channels = ["above_wheel_1.az", "hull.pitch"]
percentiles = [50, 95]
comfort = [{ channel = "above_wheel_1.az", weighting = "Wk" }]
"""


def test_dask_local_cluster_gives_the_table_of_the_command_line(tmp_path, run_cli):
    f = tmp_path / "small.toml"
    f.write_text(SMALL)
    # the same path string for both (it is part of the table's metadata)
    path = str(f)
    run_cli("study", "run", path, "--out", str(tmp_path / "cli"), "--quiet")
    study = td.Study(path)
    assert study.n_cases == 6 and study.columns == ["vehicle.suspension.station[*].damper.rotary"]
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        table = study.run(tmp_path / "dask", client=client)
    for name in ("study.csv", "study.parquet", "study_stats.csv"):
        a = (tmp_path / "cli" / name).read_bytes()
        b = (tmp_path / "dask" / name).read_bytes()
        assert a == b, f"{name}: Dask and the command line differ"
    cli_table = pd.read_parquet(tmp_path / "cli" / "study.parquet")
    pd.testing.assert_frame_equal(table, cli_table)
    assert list(table["case"]) == list(range(6))
    assert (table["status"] == "completed").all()
    assert table["above_wheel_1.az_rms"].nunique() == 6
    # the percentiles of |x| and the ISO 2631-1 figures travel through Dask the same way
    for c in ("above_wheel_1.az_abs_p95", "hull.pitch_abs_p50", "above_wheel_1.az_weighted_rms_wk",
              "above_wheel_1.az_mtvv_wk"):
        assert table[c].notna().all() and table[c].nunique() == 6, c
    assert (table["above_wheel_1.az_abs_p95"] <= table["above_wheel_1.az_peak"]).all()
    # run here without a client: the same table again
    local = study.run(tmp_path / "local")
    pd.testing.assert_frame_equal(local, cli_table)


def test_a_bad_study_file_raises_the_input_error_with_file_line_and_key(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('[[parameter]]\npath = "vehicle.hull.mass"\nvalus = [1.0]\n')
    with pytest.raises(td.InputError) as e:
        td.Study(f)
    p = e.value.problems[0]
    assert p.file == str(f) and p.line == 3 and "valus" in p.key, p
