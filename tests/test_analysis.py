"""LTI analysis: plant models, the §3.3.1 correspondence table, closed loops and `ddarm
analyze` / `ddarm identify`."""

from __future__ import annotations

import json
import subprocess
import sys

import control as ct
import numpy as np
import pytest

from ddarm.analysis import MODIFIED_2_7_5 as M
from ddarm.analysis.correspondence import equivalent_force_law, h_of
from ddarm.analysis.laws import closed_loop, closed_loop_poles, stability_limit_gain


def _same_tf(a: ct.TransferFunction, b: ct.TransferFunction) -> bool:
    s = 1j * np.logspace(-1, 4, 25)
    return np.allclose(a(s), b(s), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(
    ("w_i", "name", "gains"),
    [
        ((3.0, 0, 0, 0, 2.0), "proportional", {"k_fp": 1.5}),
        ((0, 3.0, 0, 2.0, 0), "proportional", {"k_fp": 1.5}),
        ((3.0, 0, 0, 2.0, 0), "integral", {"k_fi": 1.5}),
        ((0, 3.0, 2.0, 0, 0), "integral", {"k_fi": 1.5}),
        ((0, 3.0, 0, 0, 2.0), "derivative", {"k_fd": 1.5}),
        ((4.0, 3.0, 0, 2.0, 0), "proportional_integral", {"k_fp": 1.5, "k_fi": 2.0}),
        ((4.0, 3.0, 0, 0, 2.0), "pd", {"k_fp": 2.0, "k_fd": 1.5}),
        ((4.0, 0, 0, 2.0, 6.0), "p_filtered", {"k_fp": 2.0, "a": 3.0}),
        ((4.0, 3.0, 0, 2.0, 6.0), "pd_filtered", {"k_fp": 2.0, "k_fd": 1.5, "a": 3.0}),
        ((4.0, 0, 2.0, 6.0, 0), "low_pass", {"k_fp": 2.0, "a": 3.0}),
    ],
)
def test_correspondence_table_entry(w_i, name, gains):
    """Each row of §3.3.1's table: W/I is the named force-based law with those gains."""
    law = equivalent_force_law(*w_i)
    assert law.name == name
    assert law.gains == pytest.approx(gains)
    assert _same_tf(law.tf(), h_of(*w_i))


def test_correspondence_rejects_unlisted():
    """A combination outside the table is an error, not a guess."""
    with pytest.raises(ValueError, match="not in the"):
        equivalent_force_law(1.0, 1.0, 1.0, 1.0, 1.0)


def test_second_order_model_is_the_stiff_sensor_limit():
    """Eq. 2.32 tends to eq. 2.18 as the sensor becomes rigid (k2 → ∞), at low frequency."""
    from dataclasses import replace

    stiff = replace(M, k2=1e12, c2=0.0)
    s = 1j * np.array([1.0, 10.0, 80.0, 200.0])
    np.testing.assert_allclose(stiff.tf_fourth_order()(s), M.tf_second_order()(s), rtol=1e-4)


def test_closed_loop_p_is_eq_3_6():
    """P with feedforward: F_m/F_c = (1 + K_fp) G / (1 + K_fp G) (eq. 3.6)."""
    G = M.tf_fourth_order()
    k = 0.4
    assert _same_tf(closed_loop("proportional", k, G), (1 + k) * G / (1 + k * G))


def test_stability_limit_is_where_poles_cross():
    """Just below the limit every pole is in the left half plane, just above one is not."""
    G = M.tf_fourth_order()
    k = stability_limit_gain("integral", G)
    assert np.max(closed_loop_poles("integral", 0.999 * k, G).real) < 0
    assert np.max(closed_loop_poles("integral", 1.001 * k, G).real) > 0


def _ddarm(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "ddarm", *args], capture_output=True, text=True, timeout=300
    )


def test_cli_analyze_json_and_figures(tmp_path):
    """`ddarm analyze --json` has the documented keys; --out writes the three figures."""
    r = _ddarm(
        "analyze", "--law", "proportional", "--gains", "0:1.5:4", "--out", str(tmp_path), "--json"
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in (
        "gain_margin",
        "gain_margin_freq_rad_s",
        "phase_margin_deg",
        "phase_margin_freq_rad_s",
        "stability_limit_gain",
        "poles",
    ):
        assert key in d
    assert len(d["poles"]) == 4 and abs(d["gain_margin"] - 1.2055) < 1e-3
    assert {p.name for p in tmp_path.iterdir()} == {
        ".ddarm-manifest.json",  # the files ddarm wrote there (ddarm.results.outputs)
        "root_locus.png",
        "root_locus_enlarged.png",
        "bode.png",
    }


def test_cli_analyze_linearize_and_simulate(tmp_path):
    """--linearize lists both pole sets; --simulate puts the model's and the simulated limit
    on one figure."""
    r = _ddarm(
        "analyze",
        "--plant",
        "ch6_fig6_1_proportional",
        "--law",
        "proportional",
        "--gains",
        "0.25:1.25:5",
        "--linearize",
        "--simulate",
        "--out",
        str(tmp_path),
        "--json",
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert len(d["linearization"]["model_poles"]) == 4 and d["linearization"]["mujoco_axis_poles"]
    assert (
        d["simulated"]["first_unstable_gain"] == 0.75
        and abs(d["stability_limit_gain"] - 1.2055) < 1e-3
    )
    assert (tmp_path / "prediction.png").is_file()


def test_cli_analyze_bad_law_exits_2():
    """An unknown law is bad input: exit 2 with the valid names."""
    r = _ddarm("analyze", "--law", "q")
    assert r.returncode == 2 and "pd_filtered" in r.stderr


def test_cli_identify_saved_run(tmp_path):
    """`ddarm identify` reads a saved tap-test run and writes the hysteresis figures."""
    assert (
        _ddarm("run", "ch2_tap_test", "--out", str(tmp_path / "tap"), "--no-plots").returncode == 0
    )
    r = _ddarm("identify", str(tmp_path / "tap"), "--out", str(tmp_path / "id"), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert abs(d["omega_rad_s"] - 90.0) < 9.0 and d["thesis"]["sigma_per_s"] == -11.3
    assert (tmp_path / "id" / "hysteresis_position.png").is_file()


def test_an_arm_without_the_quill_is_refused_by_the_fourth_order_model(monkeypatch):
    """m_A is the DD Arm II's body 'quill' and what it carries; an arm without that body
    gets an error naming plant.model, not the last body's mass read by index −1."""
    import mujoco

    from ddarm.errors import ScenarioError
    from ddarm.run import loop
    from ddarm.run.plant_params import fourth_order_of
    from ddarm.scenario import load_scenario

    sim = loop.build(load_scenario("ch6_fig6_2_integral"))
    real = mujoco.mj_name2id
    monkeypatch.setattr(mujoco, "mj_name2id", lambda m, kind, name: -1 if name == "quill"
                        else real(m, kind, name))  # fmt: skip
    with pytest.raises(ScenarioError, match="quill"):
        fourth_order_of(sim)
