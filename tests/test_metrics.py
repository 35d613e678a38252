"""Metrics on known signals."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from hydrocosim.unit import metrics
from hydrocosim.unit.scenario import Scenario
from hydrocosim.unit.summary import RECORD_KEYS, record, summarize


def test_peak_and_its_time():
    t = np.linspace(0.0, 10.0, 1001)
    x = 1.0 + 0.5 * np.exp(-((t - 4.2) ** 2))
    value, when = metrics.peak(t, x)
    assert value == pytest.approx(1.5) and when == pytest.approx(4.2)
    value, when = metrics.peak(t, x, 6.0, 10.0)  # window: the maximum is at its start
    assert when == pytest.approx(6.0) and value == pytest.approx(1.0 + 0.5 * math.exp(-3.24))
    assert all(math.isnan(v) for v in metrics.peak(t, x, 20.0, 30.0))


def test_amplitude_of_a_sampled_oscillation_is_refined_between_samples():
    # 0.4 mm at 3.2 Hz sampled every 10 ms (31 samples per period), peak between two samples
    t = np.arange(0.0, 0.2, 0.01)  # less than a period: one maximum of |x|
    x = 4e-4 * np.cos(2 * np.pi * 3.2 * (t - 0.105))
    raw = metrics.max_abs(x, refine=False)
    assert raw == pytest.approx(4e-4 * math.cos(2 * np.pi * 3.2 * 0.005))  # 0.5 % low
    assert metrics.max_abs(x) == pytest.approx(4e-4, rel=2e-4)
    assert metrics.max_abs(-x) == pytest.approx(4e-4, rel=2e-4)


def test_radial_amplitude_of_an_orbit():
    t = np.arange(0.0, 1.0, 0.01)
    x, y = 3e-4 * np.cos(20 * t), 2e-4 * np.sin(20 * t)
    ax, ay, ar = metrics.amplitudes(t, x, y)
    assert ax == pytest.approx(3e-4, rel=1e-3) and ay == pytest.approx(2e-4, rel=1e-3)
    assert ar == pytest.approx(3e-4, rel=1e-3)
    circle = metrics.radial_max(np.full(5, 3.0), np.full(5, 4.0))
    assert circle == 5.0


def test_refined_max_at_the_ends_and_empty():
    assert metrics.refined_max(np.array([3.0, 2.0, 1.0])) == 3.0
    assert math.isnan(metrics.refined_max(np.array([])))
    assert math.isnan(metrics.max_abs(np.array([])))


def test_response_time_of_a_decaying_exponential():
    tau, t_step = 3.0, 20.0
    t = np.arange(0.0, 60.0, 0.001)
    x = np.where(t < t_step, 0.0, 0.1 * np.exp(-(t - t_step) / tau))
    assert metrics.response_time(t, x, t_step, 0.0, 0.02) == pytest.approx(
        tau * math.log(50.0), abs=2e-3
    )
    assert metrics.response_time(t, x, t_step, 0.0, 0.01) == pytest.approx(
        tau * math.log(100.0), abs=2e-3
    )


def test_response_time_of_a_damped_oscillation_and_unsettled_signal():
    t = np.arange(0.0, 40.0, 0.01)
    x = np.exp(-t / 2.0) * np.cos(2.0 * t)
    rt = metrics.response_time(t, x, 0.0, 0.0, 0.02)
    assert 2.0 * math.log(50.0) - 1.6 < rt <= 2.0 * math.log(50.0)
    assert math.isnan(metrics.response_time(t, np.cos(t), 0.0, 0.0))
    assert metrics.response_time(t, np.zeros_like(t), 0.0, 0.0) == 0.0


def test_settled_window_and_relative_change():
    t = np.arange(0.0, 60.01, 0.01)
    assert metrics.settled_window(t) == pytest.approx((55.0, 60.0))
    assert metrics.relative_change(0.233, 0.205) == pytest.approx(0.13658536)
    assert math.isnan(metrics.relative_change(1.0, 0.0))


@pytest.mark.parametrize(
    ("speed", "head", "ok"),
    [
        (1.41, 1.22, True),
        (1.45, 1.30, True),
        (1.50, 1.16, False),
        (1.34, 1.301, False),
        (1.66, 1.21, False),
    ],
)
def test_guarantee_check(speed, head, ok):
    speed_rise, head_rise, passed = metrics.guarantee_check(speed, head, 1.0)
    assert speed_rise == pytest.approx(speed - 1.0) and head_rise == pytest.approx(head - 1.0)
    assert passed is ok


def _frame(t, speed, head, x1, y1):
    return pd.DataFrame(
        {
            "time": t,
            "Shafting.speed": speed,
            "PenstockTurbine.head": head,
            "Shafting.x1": x1,
            "Shafting.y1": y1,
            "Shafting.x2": x1,
            "Shafting.y2": y1,
        }
    )


def test_summary_of_a_closure_law():
    t = np.round(np.arange(0.0, 30.0001, 0.01), 10)
    speed = 1.0 + 0.4 * np.sin(np.pi * t / 20.0)  # max 1.4 at t = 10
    head = 1.0 + 0.25 * np.exp(-((t - 4.0) ** 2))  # max 1.25 at t = 4
    speed[t > 25] = 3.0  # after T_close
    ring = 5e-4 * np.cos(20 * t), 5e-4 * np.sin(20 * t)
    sc = Scenario.model_validate(
        {
            "scenario": {
                "case": "1.2",
                "formulation": "per-unit",
                "parameter_set": "fit5",
                "end_time": 30.0,
            },
            "governor": {"mode": "law", "law": [[0, 1], [4, 0.6], [20, 0]]},
            "paper": {"speed_max": 1.41, "guarantee_pass": True},
        }
    )
    s = summarize(_frame(t, speed, head, *ring), sc, True)
    # the verdict covers the whole run: a speed of 3 after T_close is not outside its window
    assert s["speed_max"] == 3.0 and s["speed_max_full"] == 3.0
    assert s["speed_max_law"] == pytest.approx(1.4)
    assert s["speed_max_law_time"] == pytest.approx(10.0)
    assert s["guarantee_pass"] is None
    assert s["guarantee_note"].startswith("not judged: the unit did not come to rest")
    speed[t > 25] = np.linspace(1.0, 0.5, int(np.sum(t > 25)))  # slowing down after closure
    s = summarize(_frame(t, speed, head, *ring), sc, True)
    assert s["speed_max"] == pytest.approx(1.4) and s["speed_max_time"] == pytest.approx(10.0)
    assert s["guarantee_note"] is None
    assert s["head_max"] == pytest.approx(1.25) and s["head_max_time"] == pytest.approx(4.0)
    assert s["rotor_x_max_mm"] == pytest.approx(0.5, rel=1e-3)
    assert s["rotor_amplitude_max"] == pytest.approx(0.5, rel=1e-3)
    assert s["guarantee_pass"] is True and s["speed_rise"] == pytest.approx(0.4)
    assert s["settled_amplitude"] is None
    rec = record(s)
    assert list(rec)[: len(RECORD_KEYS)] == list(RECORD_KEYS)
    assert rec["case"] == "1.2" and rec["complete"] is True


def test_summary_of_a_load_step():
    t = np.round(np.arange(0.0, 60.0001, 0.01), 10)
    amp = np.where(t < 20.0, 2e-4, 2.4e-4)
    x1, y1 = amp * np.cos(20 * t), amp * np.sin(20 * t)
    speed = np.where(t < 20.0, 0.0, 0.01 * np.exp(-(t - 20.0) / 4.0))
    sc = Scenario.model_validate(
        {
            "scenario": {"case": "load-5", "formulation": "deviation", "end_time": 60.0},
            "load": {"changes": [{"time": 20.0, "value": -0.05}]},
        }
    )
    s = summarize(_frame(t, speed, np.zeros_like(t), x1, y1), sc, True)
    assert s["steady_x_max_mm"] == pytest.approx(0.2, rel=1e-3)
    assert s["settled_x_max_mm"] == pytest.approx(0.24, rel=1e-3)
    assert s["settled_amplitude"] == pytest.approx(0.24, rel=1e-3)
    assert s["settled_change_x"] == pytest.approx(0.2, rel=1e-2)
    assert s["response_time"] == pytest.approx(4.0 * math.log(50.0), abs=0.02)
    assert s["guarantee_pass"] is None
    # an incomplete run has no settled amplitude
    assert summarize(_frame(t, speed, 0 * t, x1, y1), sc, False)["settled_amplitude"] is None
