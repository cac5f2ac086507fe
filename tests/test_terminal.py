"""Terminal output (issue 15, part 2): a run's summary is a clean table, numbers to four significant
figures with the unit their key names, no Python reprs, its segments a table of their own; help
without markup; lists in natural order; whole sweep headers; progress for reproduce; other tools'
logs summarized in one line; exact times in errors."""

from __future__ import annotations

import numpy as np
from typer.testing import CliRunner

from ddarm.cli.app import app
from ddarm.cli.tables import number, records, text
from ddarm.core.units import unit_of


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


def test_help_has_no_markup_artifacts():
    """No reST double backticks, no escaped brackets, no HTML-eaten placeholders in any
    command's --help; a paragraph is one paragraph (no hard breaks inside a sentence)."""
    import typer.main

    command = typer.main.get_command(app)
    for name in ["", *command.commands]:  # type: ignore[attr-defined]
        r = CliRunner().invoke(app, [*([name] if name else []), "--help"], env={"COLUMNS": "200"})
        assert r.exit_code == 0, name
        for bad in ("``", "\\[", ":mod:", "out/sweep_.", "map-.jsonl"):
            assert bad not in r.output, f"ddarm {name} --help shows {bad!r}"
    r = CliRunner().invoke(app, ["--help"], env={"COLUMNS": "200"})
    assert "everything human goes to stderr. Exit codes" in r.output  # one reflowed paragraph


def test_natural_sort_order():
    from ddarm.core.names import natural_key

    names = ["ch6_fig6_10_x", "ch6_fig6_2_x", "ch6_fig6_1_x", "ch2_tap", "ch6_fig6_19"]
    assert sorted(names, key=natural_key) == [
        "ch2_tap", "ch6_fig6_1_x", "ch6_fig6_2_x", "ch6_fig6_10_x", "ch6_fig6_19",
    ]  # fmt: skip
    import json

    r = CliRunner().invoke(app, ["list", "--json"])
    scenarios = list(json.loads(r.stdout)["scenarios"])
    assert scenarios.index("ch6_fig6_2_integral") < scenarios.index("ch6_fig6_10_integral_impact")
    assert scenarios == sorted(scenarios, key=natural_key)


def test_sweep_headers_are_whole_keys():
    """Every grid key is in the header whole, a line per dotted part: on a wide terminal each
    part unbroken, on an 80-column one wrapped but never cut with an ellipsis."""
    import io

    from rich.console import Console

    import ddarm.cli.batch as cli

    row = {"controller.gains.k_fp": 0.25, "plant.environment_params.stiffness_N_per_m": 4e4,
           "stable": True, "contact_losses": 0, "peak_force_meas_N": 31.234,
           "dominant_freq_rad_s": 91.1}  # fmt: skip
    outs = {}
    old = cli.err
    try:
        for width in (80, 200):
            buf = io.StringIO()
            cli.err = Console(file=buf, width=width, force_terminal=False)
            cli._sweep_table("press_soft", list(row)[:2], [row])
            outs[width] = buf.getvalue()
    finally:
        cli.err = old
    assert "…" not in outs[80] and "…" not in outs[200]
    for part in ("controller.gains.", "k_fp", "plant.environment_params.", "stiffness_N_per_m"):
        assert part in outs[200], part
    assert "31.23 N" in outs[80] and "91.1 rad/s" in outs[80]


def test_reproduce_counts_its_claims_as_it_goes():
    """The progress of `ddarm reproduce` counts every claim of the target (its total is
    what the bar shows)."""
    from ddarm.reproduce import count_claims, run_claims

    seen: list[str] = []
    claims = run_claims("fig6.13", seen.append)
    assert len(seen) == len(claims) == count_claims("fig6.13") == 1


def test_mujoco_warnings_are_one_line_and_the_error_time_is_mujocos(tmp_path):
    """A diverging RK4 run: MuJoCo's dozens of warnings become one summary line (none of them
    streamed), and the error says when MuJoCo found the bad state (its "Time = ..."), not the
    start of the tick."""
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, "-m", "ddarm", "run", "press_soft", "--set", 'plant.integrator="RK4"',
         "--set", "duration_s=1", "--no-plots", "--out", str(tmp_path / "run")],
        capture_output=True, text=True, cwd=tmp_path, timeout=120,
    )  # fmt: skip
    assert r.returncode == 1, r.stderr
    assert "Linesearch objective is not convex" not in r.stdout + r.stderr
    summary = [ln for ln in r.stderr.splitlines() if ln.startswith("MuJoCo: ")]
    assert len(summary) == 1 and "solver warnings (" in summary[0], r.stderr
    assert "unstable-state warning" in summary[0]
    assert "t = 0.0013 s (MuJoCo's time of its first bad state" in r.stderr
    assert "bad qacc at degree of freedom 'j1' (MuJoCo's DOF 0)" in r.stderr  # as the line says
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_a_tools_log_is_counted_without_its_colours():
    """The rerun viewer's INFO lines (ANSI-coloured) are counted, not streamed; an ERROR line
    is passed on, without its escapes."""
    import io
    import os

    from ddarm.core.toollogs import ToolLog

    r, w = os.pipe()
    lines = [
        "\x1b[2m2026-12-16T17:00:00Z\x1b[0m \x1b[32mINFO\x1b[0m re_grpc_server: Listening",
        "\x1b[32mINFO\x1b[0m re_web_viewer_server: Serving on http://127.0.0.1:9090",
        "\x1b[31mERROR\x1b[0m re_viewer: could not open the file",
    ]
    os.write(w, ("\n".join(lines) + "\n").encode())
    os.close(w)
    echo = io.StringIO()
    log = ToolLog("rerun", os.fdopen(r, "rb"), echo=echo)
    log.join()
    assert log.summary() == "rerun: 3 log lines (2 INFO, 1 ERROR)"
    assert echo.getvalue() == "rerun: ERROR re_viewer: could not open the file\n"
    assert all("\x1b" not in ln for ln in log.lines)


def test_reproduce_draws_a_bar_with_its_count_on_a_terminal(tmp_path):
    """On a terminal, `ddarm reproduce` shows a bar counting claims, figures and analysis
    figures against their total (here 1 + 1 + 1 for fig6.13), with the time left."""
    import io
    import re

    from rich.console import Console

    import ddarm.cli.common as common
    import ddarm.cli.reproducing as cli

    buf = io.StringIO()
    old = common.err, cli.err
    common.err = cli.err = Console(file=buf, width=120, force_terminal=True)
    try:
        r = CliRunner().invoke(app, ["reproduce", "fig6.13", "--out", str(tmp_path)])
    finally:
        common.err, cli.err = old
    assert r.exit_code == 0, r.output
    shown = re.sub(r"\x1b\[[0-9;?]*[ -/]*[@-~]", "", buf.getvalue())
    assert "reproduce fig6.13" in shown
    assert re.search(r"\b[0-3]/3\b", shown), shown[:2000]
    assert "3/3" in shown or "-:--:--" in shown or re.search(r"\d:\d\d:\d\d", shown)
