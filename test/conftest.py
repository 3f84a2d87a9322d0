"""Shared test set-up: an isolated ROS 2 domain on loopback for each test session; the
lanes' markers; the CPU hog of ``--under-load``.

Lanes (markers registered in pyproject.toml):
- ``process``: the test starts other processes (it uses ``child_env``): what only the
  process boundary shows (discovery, QoS, transport, signals, the CLI as a program).
  Every ``process`` test is also ``slow``.
- ``slow``: the test takes more than a few seconds.
- ``-m "not slow"`` (``scripts/test.sh --fast``): the in-process lane.
- ``--under-load``: two busy-loop processes (one per core) run for the whole session, as
  on a shared machine (``.ci/run`` runs the ``process`` lane so).

In parallel (pytest-xdist, ``scripts/test.sh`` passes ``-n``):
- each worker has its own ROS domain (``worker_domain_ids``), in its process and in every
  child's environment, so two workers' nodes never see each other;
- with a worker per core or more, each worker's BLAS has one thread (``OPENBLAS_NUM_THREADS``);
- the CPU hog is started once, by the controller, for the whole run (not once per worker);
- a ``quiet_only`` test runs with no other test beside it: every test holds a shared lock
  for its whole run (set-up, call, tear-down), a ``quiet_only`` test the exclusive one;
- whole modules go to the workers, the longest first (``pytest_collection_modifyitems``).
"""
from __future__ import annotations

import contextlib
import fcntl
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from support.parallel import worker_domain_ids

ROOT = Path(__file__).resolve().parents[1]
REFDATA = ROOT.parent / "shared" / "refdata"

# Before rclpy is imported anywhere: a domain of our own (the pid picks one of 1-100 so two
# runs on one machine do not talk to each other), discovery on this host only, and field
# type checks on every message assignment.
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))


if os.environ.get("PYTEST_XDIST_WORKER", "").startswith("gw"):
    # one domain per worker: set before rclpy is imported, inherited by every child process
    _base = int(os.environ.setdefault("TRACKVIB_TEST_DOMAIN_BASE", os.environ["ROS_DOMAIN_ID"]))
    os.environ["ROS_DOMAIN_ID"] = str(worker_domain_ids(
        _base, int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")))[
        int(os.environ["PYTEST_XDIST_WORKER"][2:])])
    # a worker per core: one BLAS thread each (numpy is not imported yet; inherited by the
    # children). Two OpenBLAS threads per worker on two cores only compete: the metro
    # track's model build took 7.6 s of CPU (9.1 s wall) with two, 4.1 s (7.9 s) with one,
    # measured with the suite running beside it
    if int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")) >= (os.cpu_count() or 1):
        for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ.setdefault(_var, "1")
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["ROS_PYTHON_CHECK_FIELDS"] = "1"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
# This process stays a plain Fast DDS process: the CLI run in process (support/cli.py) would
# otherwise point Fast DDS at trackvib's bundled profile (ros.transport) for the rest of the
# run, and a test that needs a plain process (test_transport_profile.py) would depend on the
# order of the tests. Child processes start as a user's do, without this (python_env).
_FASTDDS_SETTINGS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE",
                     "FASTDDS_BUILTIN_TRANSPORTS")
_PLAIN_HERE_ONLY = not any(name in os.environ for name in _FASTDDS_SETTINGS)
if _PLAIN_HERE_ONLY:
    os.environ["FASTDDS_BUILTIN_TRANSPORTS"] = "DEFAULT"


#: the measured cost of each module (s: the sum of its tests' set-up, call and tear-down on
#: one xdist worker of a whole run as scripts/test.sh runs it: -n 3 on the 2-core machine),
#: written by ``--record-module-costs`` (run it on a clean clone, as CI: with colcon's build
#: cached in build/colcon-test that module costs a third); the order of the run
#: (``pytest_collection_modifyitems``)
MODULE_COSTS = Path(__file__).resolve().parent / "module_costs.json"
#: a module not in the table (new since it was written): this per slow test, this per other
UNMEASURED_SLOW_S, UNMEASURED_FAST_S = 5.0, 0.1


def pytest_addoption(parser):
    parser.addoption("--under-load", action="store_true",
                     help="run the session with a CPU hog on every core (two busy loops on "
                          "this 2-core machine)")
    parser.addoption("--record-module-costs", action="store_true",
                     help=f"write each module's measured time to {MODULE_COSTS.name} (the "
                          "order of later runs); run the whole suite, quiet, as "
                          "scripts/test.sh does")


def _is_worker(config) -> bool:
    return hasattr(config, "workerinput")


def pytest_configure(config):
    """The controller (or the only process): the run's CPU hog and the quiet_only lock."""
    if _is_worker(config):
        return
    if "TRACKVIB_TEST_LOCKS" not in os.environ:    # inherited by the xdist workers
        config._trackvib_locks = tempfile.TemporaryDirectory(prefix="trackvib-test-locks-")
        os.environ["TRACKVIB_TEST_LOCKS"] = config._trackvib_locks.name
    config._trackvib_hogs = []
    if config.getoption("--under-load"):
        # one busy loop per core for the whole run, however many workers run the tests
        config._trackvib_hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
                                 for _ in range(os.cpu_count() or 2)]
    if config.getoption("--record-module-costs"):
        config.pluginmanager.register(_ModuleCosts(), "trackvib-module-costs")


def pytest_unconfigure(config):
    for h in getattr(config, "_trackvib_hogs", []):
        h.kill()
    for h in getattr(config, "_trackvib_hogs", []):
        h.wait(timeout=30)
    locks = getattr(config, "_trackvib_locks", None)
    if locks is not None:
        os.environ.pop("TRACKVIB_TEST_LOCKS", None)
        locks.cleanup()


def pytest_collection_modifyitems(config, items):
    for item in items:
        if "child_env" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.process)
            item.add_marker(pytest.mark.slow)
    # the order of the run (scripts/test.sh hands whole modules to the workers in this order,
    # ``--dist loadfile --no-loadscope-reorder``; a worker takes the next module when it is
    # almost done with its current one): the most expensive modules first, by their measured
    # cost (MODULE_COSTS), so that the last modules to start are short and both workers end
    # together; the modules with quiet_only tests last (a quiet_only test waits for the other
    # worker's current test, short by then). Inside a module the order is kept
    # (module-scoped fixtures are set up once). The same order on every worker.
    def module(item) -> str:
        return item.nodeid.split("::", 1)[0]

    costs = json.loads(MODULE_COSTS.read_text()) if MODULE_COSTS.is_file() else {}
    guess: dict[str, float] = {}
    quiet: set[str] = set()
    for item in items:
        slow = item.get_closest_marker("slow") is not None
        guess[module(item)] = guess.get(module(item), 0.0) + (
            UNMEASURED_SLOW_S if slow else UNMEASURED_FAST_S)
        if item.get_closest_marker("quiet_only"):
            quiet.add(module(item))
    first = {m: i for i, m in enumerate(guess)}

    def rank(m: str) -> tuple:
        return (m in quiet, -costs.get(m, guess[m]), first[m])

    items.sort(key=lambda item: rank(module(item)))


class _ModuleCosts:
    """``--record-module-costs``: each module's set-up, call and tear-down times added up on
    the controller (which gets every worker's reports), written to MODULE_COSTS at the end
    (the longest first)."""

    def __init__(self) -> None:
        self.spent: dict[str, float] = {}

    def pytest_runtest_logreport(self, report) -> None:
        m = report.nodeid.split("::", 1)[0]
        self.spent[m] = self.spent.get(m, 0.0) + report.duration

    def pytest_sessionfinish(self, session, exitstatus) -> None:
        if not self.spent:
            return
        costs = json.loads(MODULE_COSTS.read_text()) if MODULE_COSTS.is_file() else {}
        costs.update(self.spent)            # a run of some modules keeps the others' costs
        MODULE_COSTS.write_text("{\n" + ",\n".join(
            f"{json.dumps(m)}: {t:.1f}" for m, t in sorted(costs.items(),
                                                       key=lambda kv: -kv[1])) + "\n}\n")


@contextlib.contextmanager
def _flock(path: Path, mode: int):
    with open(path, "a+b") as f:
        fcntl.flock(f, mode)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """Under xdist: a ``quiet_only`` test alone (exclusive lock), every other test beside
    others (shared lock); the turnstile lets a waiting ``quiet_only`` test in first."""
    locks = os.environ.get("TRACKVIB_TEST_LOCKS")
    if not _is_worker(item.config) or not locks:
        yield
        return
    quiet = item.get_closest_marker("quiet_only") is not None
    with contextlib.ExitStack() as held:
        with _flock(Path(locks) / "turnstile", fcntl.LOCK_EX):
            held.enter_context(_flock(Path(locks) / "tests",
                                      fcntl.LOCK_EX if quiet else fcntl.LOCK_SH))
        yield


@pytest.fixture(scope="session")
def ros_context():
    """rclpy initialised once per test session (Jazzy: init, then try_shutdown)."""
    rclpy = pytest.importorskip("rclpy")
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        context.try_shutdown()


def python_env() -> dict:
    """Environment for child processes: same domain, same interpreter set-up."""
    env = dict(os.environ)
    if _PLAIN_HERE_ONLY:
        env.pop("FASTDDS_BUILTIN_TRANSPORTS", None)
    # the repo (trackvib_ros) and test/ (the ``support`` package: helpers run as
    # ``python -m support.publish_passes``)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), str(ROOT / "test"),
                                         env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


@pytest.fixture
def child_env():
    return python_env()


@pytest.fixture(scope="session")
def session_child_env():
    """``child_env`` for module- and session-scoped fixtures (do not modify it)."""
    return python_env()


@pytest.fixture(scope="session")
def python_exe():
    return sys.executable


@pytest.fixture(scope="session")
def refdata():
    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}")
    return REFDATA
