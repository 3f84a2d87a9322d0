"""Both packages build with colcon as on a Jazzy machine, and import from the install space.

colcon needs ``--base-paths . msg_defs``: the repository root is itself a package
(trackvib_ros), so colcon does not crawl below it. The wheels' include-folder quirk is
handled by the same cmake file scripts/setup.sh injects (not needed with apt's ROS).
"""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
COPY = ["package.xml", "setup.py", "setup.cfg", "pyproject.toml", "resource", "trackvib_ros",
        "msg_defs", "launch", "config"]
VENV = Path(sys.prefix)


@pytest.mark.slow
def test_colcon_build_and_import(tmp_path):
    colcon = shutil.which("colcon", path=str(VENV / "bin")) or pytest.skip("colcon missing")
    ws = tmp_path / "ws"
    ws.mkdir()
    for name in COPY:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, ws / name, ignore=shutil.ignore_patterns("__pycache__"))
        elif src.exists():
            shutil.copy2(src, ws / name)
    env = dict(os.environ, AMENT_PREFIX_PATH=str(VENV), CMAKE_PREFIX_PATH=str(VENV))
    env.pop("PYTHONPATH", None)
    cmd = [colcon, "build", "--base-paths", ".", "msg_defs", "--event-handlers", "console_cohesion-",
           "--cmake-args", f"-DPython3_EXECUTABLE={sys.executable}", "-DBUILD_TESTING=OFF",
           f"-DCMAKE_PROJECT_INCLUDE={ROOT / 'scripts/cmake/wheel_include_fix.cmake'}"]
    result = subprocess.run(cmd, cwd=ws, env=env, capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert "2 packages finished" in result.stdout + result.stderr

    install = ws / "install"
    site = f"lib/python{sys.version_info.major}.{sys.version_info.minor}/site-packages"
    env["PYTHONPATH"] = os.pathsep.join(
        [str(install / "trackvib_msgs" / site), str(install / "trackvib_ros" / site)])
    env["LD_LIBRARY_PATH"] = os.pathsep.join(
        [str(install / "trackvib_msgs" / "lib"), env.get("LD_LIBRARY_PATH", "")])
    env["AMENT_PREFIX_PATH"] = os.pathsep.join(
        [str(install / "trackvib_msgs"), str(install / "trackvib_ros"), str(VENV)])
    probe = ("import trackvib_msgs.msg as m, trackvib_ros, rclpy.serialization as s\n"
             "b = m.AccelerationBlock(station_id='x', samples_per_channel=1)\n"
             "assert s.deserialize_message(s.serialize_message(b), m.AccelerationBlock) == b\n"
             "print(m.__file__); print(trackvib_ros.__file__)\n")
    out = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    msg_file, pkg_file = out.stdout.split()
    assert msg_file.startswith(str(install / "trackvib_msgs"))
    assert pkg_file.startswith(str(install / "trackvib_ros"))
    assert (install / "trackvib_ros" / "share" / "trackvib_ros" / "package.xml").is_file()
    assert (install / "trackvib_msgs" / "share" / "trackvib_msgs" / "msg" /
            "AccelerationBlock.msg").is_file()
