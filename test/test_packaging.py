"""The dependencies are declared once (pyproject.toml) and package.xml mirrors them.

pyproject.toml's ``[project]`` lists the Python dependencies (runtime, and extras for the
optional features and the developer's tools); ``[tool.trackvib.rosdep]`` gives each its
rosdep key; package.xml must list exactly those keys (runtime and features as
exec_depend, tests as test_depend) plus the ROS packages the code imports; keys rosdistro
lacks are defined in rosdep/trackvib.yaml and install the same PyPI package. The code's
imports are checked against the declarations, so a new import without its declaration
fails here, as does a declaration nobody installs.
"""
from __future__ import annotations

import ast
import functools
import importlib.metadata
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml
from packaging.requirements import Requirement

import trackvib_ros

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
import deps  # noqa: E402  (scripts/deps.py: the reader setup.sh uses)

PYPROJECT = deps.load(ROOT / "pyproject.toml")
FEATURES = ("cluster", "foxglove", "jit", "uff", "daq")   # optional features: exec_depend
TESTS = ("test",)                                         # test_depend
TOOLS = ("docs", "lint", "bench")                         # developer tools: not in package.xml
# Keys of the mapping that rosdistro's rosdep/python.yaml defines (read there, 2026-08):
# they need no definition of ours.
UPSTREAM_KEYS = {
    "python3-numpy", "python3-scipy", "python3-yaml", "python3-matplotlib", "python3-jinja2",
    "python3-tqdm", "python3-numba", "python3-soundfile", "python3-h5py", "python3-pytest",
    "python3-hypothesis", "python3-websockets", "python3-pytest-xdist",
    "python3-pytest-timeout",
    "python3-colcon-common-extensions", "python3-rosbags-pip", "mcap-ros2-support"}
# What the launch file (not trackvib_ros) imports.
LAUNCH_PACKAGES = {"launch", "launch_ros", "ament_index_python"}


def norm(name: str) -> str:
    """A distribution name in PEP 503 normal form."""
    return re.sub(r"[-_.]+", "-", name).lower()


def names(reqs) -> set[str]:
    return {norm(Requirement(r).name) for r in reqs}


def manifest() -> ET.Element:
    return ET.parse(ROOT / "package.xml").getroot()


def tags(tag: str) -> set[str]:
    return {e.text.strip() for e in manifest().iter(tag)}


def rosdep_keys() -> dict[str, str]:
    return {norm(k): v for k, v in PYPROJECT["tool"]["trackvib"]["rosdep"].items()}


def group(*extras: str) -> set[str]:
    table = deps.groups(PYPROJECT)
    return set().union(*(names(table[g]) for g in extras))


@functools.cache
def third_party_imports() -> dict[str, set[str]]:
    """``{top-level module: {files importing it}}`` for every absolute import in
    trackvib_ros that is neither the standard library nor trackvib_ros."""
    out: dict[str, set[str]] = {}
    for f in sorted((ROOT / "trackvib_ros").rglob("*.py")):
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                mods = [node.module]
            else:
                continue
            for m in mods:
                top = m.split(".")[0]
                if top not in sys.stdlib_module_names and top != "trackvib_ros":
                    out.setdefault(top, set()).add(str(f.relative_to(ROOT)))
    return out


def test_package_xml_lists_the_rosdep_key_of_every_declared_dependency():
    keys = rosdep_keys()
    runtime = group("runtime", *FEATURES)
    tests = group(*TESTS)
    missing = sorted((runtime | tests) - set(keys))
    assert not missing, f"no rosdep key in [tool.trackvib.rosdep] for {missing}"
    unused = sorted(set(keys) - runtime - tests)
    assert not unused, f"[tool.trackvib.rosdep] maps undeclared dependencies {unused}"
    exec_deps, test_deps = tags("exec_depend"), tags("test_depend")
    python_keys = set(keys.values())
    assert {keys[n] for n in runtime} == exec_deps & python_keys
    assert {keys[n] for n in tests} == test_deps & python_keys
    # the rest of package.xml is ROS packages: each one imported by the code or the launch
    ros = exec_deps - python_keys
    imported = set(third_party_imports()) | LAUNCH_PACKAGES
    assert ros <= imported, f"package.xml names ROS packages nothing imports: {ros - imported}"
    assert not test_deps - python_keys
    assert not group(*TOOLS) & set(keys), "developer tools stay out of package.xml"


def test_every_key_rosdistro_lacks_is_defined_here_for_the_same_pypi_package():
    custom = yaml.safe_load((ROOT / "rosdep" / "trackvib.yaml").read_text())
    by_key = {v: n for n, v in rosdep_keys().items()}
    for key, pypi in by_key.items():
        if key in UPSTREAM_KEYS:
            assert key not in custom, f"{key} is rosdistro's: do not redefine it"
            continue
        assert key in custom, f"{key} ({pypi}) is neither rosdistro's nor in rosdep/trackvib.yaml"
        for platform, rule in custom[key].items():
            assert names(rule["pip"]["packages"]) == {pypi}, (key, platform)
    assert set(custom) <= set(by_key), "rosdep/trackvib.yaml defines keys nobody uses"


def test_every_import_of_the_code_is_declared():
    """Each third-party module trackvib_ros imports comes from a declared distribution
    (pyproject.toml: runtime or an extra), or is a ROS package package.xml names."""
    declared = group("runtime", *FEATURES)
    ros = tags("exec_depend")
    dists = importlib.metadata.packages_distributions()
    undeclared = {}
    for module, files in third_party_imports().items():
        if module in ros:
            continue
        provided = {norm(d) for d in dists.get(module, [])}
        if not provided & declared:
            undeclared[module] = (sorted(provided), sorted(files)[:3])
    assert not undeclared, f"imported but not declared in pyproject.toml: {undeclared}"


def test_the_runtime_dependencies_are_not_optional_features():
    """An extra's distribution is not also a runtime dependency, and no extra is empty."""
    runtime = group("runtime")
    for extra in FEATURES + TESTS + TOOLS:
        reqs = group(extra)
        assert reqs, extra
        assert not reqs & runtime, (extra, reqs & runtime)


def test_one_version_everywhere():
    assert PYPROJECT["project"]["version"] == manifest().findtext("version") \
        == trackvib_ros.__version__


def test_the_environment_satisfies_what_is_declared():
    """The venv the tests run in (made by scripts/setup.sh from these lists) holds every
    requirement of ``dev``: a declaration with an impossible version bound fails here."""
    bad = []
    for spec in deps.groups(PYPROJECT)["dev"]:
        req = Requirement(spec)
        try:
            have = importlib.metadata.version(req.name)
        except importlib.metadata.PackageNotFoundError:
            bad.append(f"{req.name}: not installed")
            continue
        if not req.specifier.contains(have, prereleases=True):
            bad.append(f"{req.name} {have} does not satisfy {req.specifier}")
    assert not bad, bad


def test_deps_script_prints_the_groups(capsys):
    assert deps.main(["runtime", "test"]) == 0
    printed = capsys.readouterr().out.split()
    assert printed == PYPROJECT["project"]["dependencies"] + \
        PYPROJECT["project"]["optional-dependencies"]["test"]
    dev = deps.groups(PYPROJECT)["dev"]
    assert "pyoctaveband==2.0.*" not in dev and "numba>=0.59" in dev
    assert set(PYPROJECT["build-system"]["requires"]) <= set(dev)
    assert deps.main(["nonsense"]) == 2
    assert "unknown: nonsense" in capsys.readouterr().err


@pytest.mark.parametrize("file", ["scripts/requirements.txt", "bench/requirements.txt"])
def test_no_second_list(file):
    assert not (ROOT / file).exists(), f"{file}: the dependencies are in pyproject.toml"
