"""Every trackvib_msgs type: rosbags CDR <-> rclpy serialisation agree field for field.

Messages are filled generically from rclpy's field introspection, with values that differ
from the defaults, so a missing or reordered field shows up as a mismatch.
"""
import array
import dataclasses
import importlib
import itertools

import numpy as np
import pytest

pytest.importorskip("rclpy")
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402

from trackvib_ros.io.typestore import trackvib_type_names, typestore  # noqa: E402

_counter = itertools.count(1)


def ros_class(full_name: str):
    pkg, _, name = full_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def filled(cls):
    """An rclpy message of ``cls`` with every field set to a distinct non-default value."""
    msg = cls()
    for field, typ in cls.get_fields_and_field_types().items():
        setattr(msg, field, value_for(typ))
    return msg


def value_for(typ: str):
    k = next(_counter)
    if typ.startswith("sequence<"):
        inner = typ[len("sequence<"):-1].split(",")[0]
        if inner == "float":
            return array.array("f", [k + 0.5, -k, 1e-3 * k])
        if inner == "double":
            return array.array("d", [k + 0.25, -k * 1e6])
        if inner.startswith("uint") or inner.startswith("int"):
            return array.array({"uint8": "B"}.get(inner, "q"), [k % 100, 1])
        return [value_for(inner), value_for(inner)]
    if typ == "string":
        return f"s{k}-é"
    if typ == "boolean":
        return True
    if typ in ("float", "double"):
        return k + 0.125
    if typ.startswith("uint") or typ.startswith("int"):
        return k % 200
    if "/" in typ:
        pkg, name = typ.split("/")
        return filled(getattr(importlib.import_module(f"{pkg}.msg"), name))
    raise AssertionError(f"unhandled field type {typ}")


def as_plain(obj):
    """Nested plain Python values of an rclpy or rosbags message, for comparison."""
    if isinstance(obj, (array.array, np.ndarray, list, tuple)):
        return [as_plain(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if dataclasses.is_dataclass(obj):  # rosbags; ROS field names are lower case, constants not
        return {f.name: as_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if f.name.islower() and not f.name.startswith("__")}
    if hasattr(obj, "get_fields_and_field_types"):
        return {f: as_plain(getattr(obj, f)) for f in obj.get_fields_and_field_types()}
    return obj


TYPES = trackvib_type_names()


def test_every_message_file_is_covered():
    assert len(TYPES) >= 10
    assert "trackvib_msgs/msg/AccelerationBlock" in TYPES


@pytest.mark.parametrize("name", TYPES)
def test_rclpy_to_rosbags(name):
    cls = ros_class(name)
    msg = filled(cls)
    decoded = typestore().deserialize_cdr(serialize_message(msg), name)
    assert_same(as_plain(decoded), as_plain(msg))


@pytest.mark.parametrize("name", TYPES)
def test_rosbags_to_rclpy(name):
    cls = ros_class(name)
    original = filled(cls)
    ts = typestore()
    rosbags_msg = ts.deserialize_cdr(serialize_message(original), name)
    raw = ts.serialize_cdr(rosbags_msg, name)
    back = deserialize_message(bytes(raw), cls)
    assert_same(as_plain(back), as_plain(original))


@pytest.mark.parametrize("name", TYPES)
def test_constants_agree(name):
    rclpy_cls = ros_class(name)
    rosbags_cls = typestore().types[name]
    rosbags_consts = {k: getattr(rosbags_cls, k) for k in dir(rosbags_cls)
                      if k.isupper() and not k.startswith("_")}
    rclpy_consts = {k: getattr(rclpy_cls, k) for k in rosbags_consts}
    assert rosbags_consts == rclpy_consts
    # and rclpy has no constant that rosbags lacks
    rclpy_all = {k for k in dir(rclpy_cls) if k.isupper() and not k.startswith("_")
                 and k != "SLOT_TYPES" and not callable(getattr(rclpy_cls, k))}
    assert rclpy_all == set(rosbags_consts)


def assert_same(got, want, path="msg"):
    if isinstance(want, dict):
        assert set(got) == set(want), path
        for key in want:
            assert_same(got[key], want[key], f"{path}.{key}")
    elif isinstance(want, list):
        assert len(got) == len(want), path
        for i, (g, w) in enumerate(zip(got, want)):
            assert_same(g, w, f"{path}[{i}]")
    elif isinstance(want, float):
        # float32 fields round to single precision on both sides identically
        assert got == want or np.float32(got) == np.float32(want), f"{path}: {got} != {want}"
    else:
        assert got == want, f"{path}: {got!r} != {want!r}"
