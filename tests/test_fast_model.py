"""The model layer's shortcuts against what they stand for, on random input.

Both engines share the model layer, so its shortcuts must be exact:

* :meth:`TypeRegistry.problems` accepts a value of a class that its kind
  always accepts (a float for a ``float``, a string for an ``id``) without
  calling :func:`value_matches`: the same problems, word for word, as the
  check that asks :func:`value_matches` of every value (written out here);
* :meth:`Snapshot.keys` answers ``in`` as :meth:`Snapshot.__contains__` does
  (the range scanners ask it once per ray);
* :meth:`RangeScanners.interpret` answers a scan whose rays all missed, with
  no ray's object in the model, with no operation without its loop: random
  scans give the operations of the loop (written out here);
* :meth:`WorldModeler.apply` checks an :class:`Upsert` without asking
  whether its id exists: random batches refused or applied as the check that
  asks it of every operation (written out here) would.
"""

from __future__ import annotations

import math
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from mapfocus.errors import DuplicateObjectError, ObjectNotFoundError, UnknownTypeError
from mapfocus.model.modeler import Delete, Insert, Op, Update, Upsert, WorldModeler
from mapfocus.model.objecttypes import (
    ATTR_KINDS,
    PLACEMENTS,
    AttributeSpec,
    ObjectType,
    TypeRegistry,
    value_matches,
)
from mapfocus.model.perception import RangeScanners, Scan
from mapfocus.model.space import EVERYWHERE, Everywhere, Point
from mapfocus.model.worldmodel import Snapshot
from mapfocus.model.worldobject import WorldObject


class _Str(str):
    """A subclass: not in the shortcut's classes, so value_matches decides."""


def _reference_problems(reg: TypeRegistry, obj: WorldObject) -> list[str]:
    """:meth:`TypeRegistry.problems` as it was: :func:`value_matches` for every value."""
    otype = reg.object_types.get(obj.type)
    if otype is None:
        return [f"unknown object type '{obj.type}'"]
    out: list[str] = []
    is_ew = isinstance(obj.location, Everywhere)
    if otype.placement == "point" and is_ew:
        out.append(f"objects of type '{obj.type}' are located at a point, not EVERYWHERE")
    if otype.placement == "everywhere" and obj.location is not EVERYWHERE:
        out.append(f"objects of type '{obj.type}' are located EVERYWHERE")
    for name, value in obj.attributes.items():
        spec = otype.attributes.get(name)
        if spec is None:
            out.append(f"type '{obj.type}' has no attribute '{name}'")
        elif not value_matches(spec.kind, value):
            out.append(f"attribute '{name}' of type '{obj.type}' expects {spec.kind}, "
                       f"got {type(value).__name__}")
    return out


_values = st.one_of(
    st.none(), st.booleans(), st.integers(-10, 10), st.integers(2**63, 2**70),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=3),
    st.builds(_Str, st.text(max_size=2)),
    st.tuples(st.floats(), st.floats()), st.lists(st.integers(0, 3), max_size=4),
    st.tuples(st.booleans(), st.integers()), st.just(b"x"), st.just(1j))
_names = st.sampled_from(["a", "b", "c", "d"])


@settings(max_examples=400, deadline=None)
@given(st.dictionaries(_names, st.sampled_from(ATTR_KINDS)), st.sampled_from(PLACEMENTS),
       st.dictionaries(_names, _values), st.booleans(), st.booleans())
def test_problems_are_the_checks_of_every_value(kinds: dict[str, Any], placement: Any,
                                                attrs: dict[str, Any], everywhere: bool,
                                                known: bool) -> None:
    reg = TypeRegistry()
    reg.add_object_type(ObjectType("t", {n: AttributeSpec(n, k) for n, k in kinds.items()},
                                   placement))
    obj = WorldObject("o", "t" if known else "u", EVERYWHERE if everywhere else Point(1, 2),
                      attrs)
    assert reg.problems(obj) == _reference_problems(reg, obj)


@given(st.lists(st.sampled_from(["a", "b", "r1:range0", "r1:range11"]), unique=True),
       st.sampled_from(["a", "b", "c", "r1:range0", "r1:range11", ""]))
def test_snapshot_keys_answer_as_the_snapshot(ids: list[str], ask: str) -> None:
    snap = Snapshot({i: WorldObject(i, "obstacle", Point(0, 0)) for i in ids}, 3)
    keys = snap.keys()  # the view the range scanners ask
    assert (ask in keys) == (ask in snap) == (ask in ids)
    assert list(keys) == list(snap) == ids


def _reference_check(known: set[str], types: TypeRegistry, batch: list[Op]) -> None:
    """``WorldModeler._check`` as it was: the same questions of every operation."""
    present: dict[str, bool] = {}
    for op in batch:
        if isinstance(op, Delete):
            oid = op.object_id
            exists = present.get(oid, oid in known)
            if not exists and not op.missing_ok:
                raise ObjectNotFoundError(oid)
            present[oid] = False
            continue
        obj = op.obj
        problems = types.problems(obj)
        if problems:
            raise UnknownTypeError(f"object '{obj.id}': " + "; ".join(problems))
        oid = obj.id
        exists = present.get(oid, oid in known)
        if isinstance(op, Update) and not exists:
            raise ObjectNotFoundError(oid)
        if isinstance(op, Insert) and exists:
            raise DuplicateObjectError(f"object '{oid}' is already in the world model")
        present[oid] = True


_ops = st.tuples(st.sampled_from(["insert", "update", "upsert", "delete", "delete?"]),
                 st.sampled_from(["a", "b", "c"]), st.sampled_from([0.5, "bad", None]))


def _op(kind: str, oid: str, radius: Any) -> Op:
    obj = WorldObject(oid, "obstacle", Point(1, 2), {"radius": radius})
    if kind.startswith("delete"):
        return Delete(oid, missing_ok=kind == "delete?")
    return {"insert": Insert, "update": Update, "upsert": Upsert}[kind](obj)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.lists(_ops, max_size=6), max_size=5))
def test_batches_are_refused_and_applied_as_the_check_of_every_op(
        batches: list[list[tuple[str, str, Any]]]) -> None:
    types = TypeRegistry({"obstacle": ObjectType("obstacle",
                                                 {"radius": AttributeSpec("radius", "float")})})
    modeler = WorldModeler(types=types)
    for spec in batches:
        batch = [_op(*s) for s in spec]
        before = dict(modeler.view.snapshot())
        try:
            _reference_check(set(before), types, batch)
            expected: str | None = None
        except (ObjectNotFoundError, DuplicateObjectError, UnknownTypeError) as e:
            expected = repr(e)
        try:
            modeler.apply(batch)
            got: str | None = None
        except (ObjectNotFoundError, DuplicateObjectError, UnknownTypeError) as e:
            got = repr(e)
        assert got == expected
        if got is not None:  # refused: nothing written
            assert dict(modeler.view.snapshot()) == before


def _reference_interpret(ring: RangeScanners, scan: Scan, world: Snapshot, t: float) -> list[Op]:
    """The range scanners' loop over every ray, as it was."""
    ops: list[Op] = []
    for k, (angle, d) in enumerate(scan.rays):
        oid = f"{ring.owner}:range{k}"
        if math.isinf(d):
            if oid in world:
                ops.append(Delete(oid, missing_ok=True))
            continue
        reach = ring.radius + d
        where = Point(scan.pose.x + reach * math.cos(angle), scan.pose.y + reach * math.sin(angle))
        ops.append(Upsert(WorldObject(oid, "obstacle", where, {"radius": 0.0}, timestamp=t,
                                      source="sensor:range")))
    return ops


_distance = st.one_of(st.just(math.inf), st.just(-math.inf), st.just(math.nan),
                      st.floats(0.0, 2.0))


@settings(max_examples=300, deadline=None)
@given(st.lists(st.lists(st.tuples(st.floats(-4, 4), _distance), max_size=14), min_size=1,
                max_size=4),
       st.sets(st.integers(0, 15)), st.booleans())
def test_the_range_scan_gives_the_operations_of_its_loop(
        scans: list[list[tuple[float, float]]], present: set[int], mine: bool) -> None:
    ring = RangeScanners("r1", lambda t: None, period=0.05, radius=0.15)
    owner = "r1" if mine else "r2"  # another robot's range objects are not the ring's
    world = Snapshot({f"{owner}:range{k}": WorldObject(f"{owner}:range{k}", "obstacle",
                                                       Point(0, 0)) for k in sorted(present)}, 1)
    for rays in scans:  # several sizes in a row: the ring's ids are made once, kept, cut
        scan = Scan(Point(1.0, 2.0), tuple(rays))
        assert repr(ring.interpret(scan, world, 0.5)) == \
            repr(_reference_interpret(ring, scan, world, 0.5))
