"""Interval estimates for the comparison, after Agarwal et al. (2021), through `rliable`: interquartile
means over training seeds with stratified-bootstrap 95 % intervals, the probability of improvement, and
bootstrap intervals of success rates over the protocol's episodes.

Every function takes a `seed` and is deterministic for it, so the comparison's JSON is the same bytes
on every rerun."""

from __future__ import annotations

from contextlib import contextmanager
from typing import Callable

import numpy as np
from rliable import library as rly
from rliable import metrics

REPS = 2000  # bootstrap replicates: the 95 % bounds move by < 1 % of their width beyond this
CONFIDENCE = 0.95


@contextmanager
def _seeded(seed: int):
    """rliable's bootstrap draws its indices from numpy's global generator (not from its `random_state`
    argument), so each estimate seeds that generator, and puts its state back after."""
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


def _interval(scores: np.ndarray, func: Callable[[np.ndarray], np.ndarray], seed: int, reps: int = REPS):
    """rliable's stratified bootstrap (runs resampled within each task) of `func` on a (runs x tasks)
    matrix: the point estimate and the (2, k) percentile interval."""
    scores = np.asarray(scores, float)
    with _seeded(seed):
        point, interval = rly.get_interval_estimates({"x": scores}, func, reps=reps, confidence_interval_size=CONFIDENCE)
    return np.asarray(point["x"], float), np.asarray(interval["x"], float)


def iqm(scores_per_run, seed: int = 0) -> dict[str, float]:
    """The interquartile mean of one score per run (training seed) and its 95 % bootstrap interval."""
    x = np.asarray(scores_per_run, float).reshape(-1, 1)
    point, ci = _interval(x, lambda s: np.array([metrics.aggregate_iqm(s)]), seed)
    return {"iqm": float(point[0]), "low": float(ci[0, 0]), "high": float(ci[1, 0]), "runs": int(len(x))}


def ratio_iqm(scores_per_run, reference: float, seed: int = 0) -> dict[str, float]:
    """IQM(scores) / reference - 1 (the gain over a deterministic reference) and its 95 % interval."""
    x = np.asarray(scores_per_run, float).reshape(-1, 1)
    if reference <= 0:
        return {"gain": float("nan"), "low": float("nan"), "high": float("nan")}
    point, ci = _interval(x, lambda s: np.array([metrics.aggregate_iqm(s) / reference - 1.0]), seed)
    return {"gain": float(point[0]), "low": float(ci[0, 0]), "high": float(ci[1, 0])}


def probability_of_improvement(x_runs, y_runs, seed: int = 0) -> dict[str, float]:
    """P(X > Y) over runs (Mann-Whitney U / (n_x n_y), ties count half) and its stratified-bootstrap 95 %
    interval (rliable)."""
    x = np.asarray(x_runs, float).reshape(-1, 1)
    y = np.asarray(y_runs, float).reshape(-1, 1)
    with _seeded(seed):
        point, interval = rly.get_interval_estimates(
            {"xy": [x, y]}, lambda a, b: np.array([metrics.probability_of_improvement(a, b)]), reps=REPS,
            confidence_interval_size=CONFIDENCE)
    return {"p": float(point["xy"][0]), "low": float(interval["xy"][0, 0]), "high": float(interval["xy"][1, 0])}


def rate_intervals(outcomes: np.ndarray, seed: int = 0) -> dict[str, list[float]]:
    """Success rates per column of a (units x conditions) 0/1 matrix (a unit: one randomised robot and
    push draw of one policy seed; a condition: an impulse) with 95 % bootstrap intervals over units."""
    o = np.asarray(outcomes, float)
    point, ci = _interval(o, lambda s: s.mean(axis=0), seed)
    return {"rate": point.tolist(), "low": ci[0].tolist(), "high": ci[1].tolist()}


def bootstrap_statistic(units: np.ndarray, statistic: Callable[[np.ndarray], float], seed: int = 0,
                        reps: int = REPS) -> dict[str, float]:
    """A statistic of a (units x conditions) matrix with a 95 % percentile-bootstrap interval over its
    rows (units resampled with replacement): the protocol's own sampling error, for a controller with no
    training seeds (the analytic law) or within one seed."""
    u = np.asarray(units, float)
    rng = np.random.default_rng(seed)
    boot = np.array([statistic(u[rng.integers(0, len(u), len(u))]) for _ in range(reps)])
    lo, hi = np.percentile(boot, [50 * (1 - CONFIDENCE), 100 - 50 * (1 - CONFIDENCE)])
    return {"value": float(statistic(u)), "low": float(lo), "high": float(hi)}
