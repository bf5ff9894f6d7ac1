"""The capture-point stepping law from Python: ``stepping=True`` on the push trials (double support)."""

from __future__ import annotations

import math

import pytest

import floatbase as fb


def test_a_backward_push_is_survived_only_with_stepping():
    # 2.5 N·s backward is past the no-step law's limit (2.33 N·s); one step behind catches it.
    push = (-2.5, 0.0, 0.0)
    assert not fb.push_survives("double", push)
    assert fb.push_survives("double", push, stepping=True)


def test_small_pushes_are_the_same_with_and_without_stepping():
    assert fb.push_survives("double", (1.5, 0.0, 0.0), stepping=True)
    assert fb.push_survives("double", (1.5, 0.0, 0.0), stepping=False)
    j = fb.largest_survived_impulse("double", math.pi, high=3.0, tolerance=0.1, stepping=True)
    j0 = fb.largest_survived_impulse("double", math.pi, high=3.0, tolerance=0.1)
    # Stepping is never worse backward. (Its gain shrank with the shared hip yaw-pitch motor: +0.09 N·s
    # at 0.1 N·s resolution, against +0.2 with the two joints independent.)
    assert j >= j0


@pytest.mark.parametrize(
    "call, error, match",
    [
        (lambda: fb.push_survives("double", (1, 0, 0), stepping="yes"), TypeError, "stepping"),
        (lambda: fb.push_survives("double", (1, 0, 0), stepping=1), TypeError, "stepping"),
        (lambda: fb.push_survives("single", (1, 0, 0), stepping=True), ValueError, "stepping=True needs stance=\"double\""),
        (lambda: fb.largest_survived_impulse("single", 0.0, stepping=True), ValueError, "stepping=True needs stance"),
        (lambda: fb.largest_survived_impulse("double", 0.0, stepping=None), TypeError, "stepping"),
    ],
)
def test_bad_stepping_values_raise_a_named_error(call, error, match):
    with pytest.raises(error, match=match):
        call()
