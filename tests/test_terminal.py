"""Terminal output (issue 15, part 2, first step): a run's summary is a clean table, numbers
to four significant figures with the unit their key names, no Python reprs, and its segments
a table of their own."""

from __future__ import annotations

import numpy as np
from typer.testing import CliRunner

from ddarm.cli.app import app
from ddarm.cli.tables import number, records, text, unit_of


def test_cells_are_numbers_with_units_never_reprs():
    assert text("steady_error_N", np.float64(9.000000000000002)) == "9 N"
    assert text("first_contact_s", 0.0033333333333333335) == "0.003333 s"
    assert text("dominant_freq_rad_s", 102.61) == "102.6 rad/s"
    assert text("force_growth_rate_per_s", -0.60651) == "-0.6065 1/s"
    assert text("settling_time_s", None) == "–"
    assert text("stable", np.bool_(True)) == "yes" and text("stable", False) == "no"
    assert text("contact_losses", np.int64(3)) == "3"
    assert text("tip_final_m", [-0.47522208663254384, 0.1]) == "[-0.4752, 0.1] m"
    assert unit_of("stiffness_N_per_m") == "N/m" and unit_of("c_Ns_per_m") == "N·s/m"
    assert unit_of("kind") == "" and unit_of("_s") == ""  # a bare suffix is no unit
    assert number(float("nan")) == "nan" and number(2.0) == "2" and number(1234567.0) == "1.235e+06"


def test_records_are_a_table_of_their_own():
    t = records("segments", [{"start_s": 0.0, "rms_error_N": 1.16512}, {"start_s": 6.0}])
    assert [c.header for c in t.columns] == ["", "1", "2"]
    assert list(t.columns[0].cells) == ["start (s)", "rms_error (N)"]
    assert list(t.columns[1].cells) == ["0", "1.165"] and list(t.columns[2].cells) == ["6", "–"]


def test_the_run_summary_prints_no_python_reprs(tmp_path):
    """`ddarm run`'s table: units on the numbers, a dash for none, the segments below it."""
    r = CliRunner().invoke(
        app, ["run", "ch6_fig6_1_proportional", "--set", "duration_s=0.6", "--no-plots",
              "--out", str(tmp_path / "run")],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    out = r.output
    for repr_ in ("np.float64", "{'", "None", "True", "[{"):
        assert repr_ not in out, out
    assert "16.53 N" in out and "rad/s" in out and "rms_error (N)" in out
    assert "settling_time (s)" in out
