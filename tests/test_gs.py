"""GS = R^3 ∪ {EveryWhere}: geometry is total and documented for EVERYWHERE."""

from __future__ import annotations

import math
import pickle

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mapfocus.errors import GeometryError, MapFocusError
from mapfocus.model.space import (
    EVERYWHERE,
    Everywhere,
    Point,
    as_location,
    bearing,
    distance,
    distance2d,
    is_everywhere,
    within,
)

coord = st.floats(-1e6, 1e6, allow_nan=False)
points = st.builds(Point, coord, coord, coord)
locations = st.one_of(points, st.just(EVERYWHERE))


def test_everywhere_is_a_singleton_that_survives_pickling() -> None:
    assert Everywhere() is EVERYWHERE
    assert pickle.loads(pickle.dumps(EVERYWHERE)) is EVERYWHERE
    assert is_everywhere(as_location("EveryWhere"))


def test_2d_points_have_z_zero() -> None:
    assert Point(1, 2) == Point(1, 2, 0)
    assert as_location((1, 2)) == Point(1.0, 2.0, 0.0)
    with pytest.raises(GeometryError):
        as_location((1, 2, 3, 4))
    with pytest.raises(GeometryError):
        as_location("somewhere")


@given(p=locations, r=st.one_of(st.floats(0, 1e9), st.just(math.inf)))
def test_everywhere_is_never_near_by_distance(p: Point | Everywhere, r: float) -> None:
    assert distance(p, EVERYWHERE) == math.inf == distance(EVERYWHERE, p)
    assert distance2d(EVERYWHERE, p) == math.inf
    assert not within(p, EVERYWHERE, r) and not within(EVERYWHERE, p, r, dims=2)
    assert math.isnan(bearing(p, EVERYWHERE)) and math.isnan(bearing(EVERYWHERE, p))


def test_everywhere_has_no_coordinates() -> None:
    with pytest.raises(MapFocusError):
        _ = EVERYWHERE.coords


@given(a=points, b=points)
def test_distance_is_a_metric_on_points(a: Point, b: Point) -> None:
    assert distance(a, b) == distance(b, a) >= 0
    assert distance(a, a) == 0
    assert distance2d(a, b) <= distance(a, b) + 1e-6
    assert within(a, b, distance(a, b) * (1 + 1e-12) + 1e-9)
