<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>trackvib_ros</name>
  <version>0.1.0</version>
  <description>Railway track vibration monitoring and track digital twin: PSDs, 1/3-octave levels, corrugation passing frequencies, a periodic track model, alerts, and MCAP recording and replay.</description>
  <maintainer email="trackvib@example.org">trackvib developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>trackvib_msgs</exec_depend>
  <!-- The Python dependencies: pyproject.toml declares them ([project] dependencies and
       extras); these are their rosdep keys ([tool.trackvib.rosdep] there), runtime and
       optional features as exec_depend, tests as test_depend (test/test_packaging.py
       checks both lists). Keys ending in -pip that rosdistro lacks are defined in
       rosdep/trackvib.yaml: add it as a rosdep source before `rosdep install`. -->
  <!-- runtime -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-zstandard-pip</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-threadpoolctl-pip</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-jinja2</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- optional features (extras cluster, foxglove, jit, uff, daq) -->
  <exec_depend>python3-dask-pip</exec_depend>
  <exec_depend>python3-distributed-pip</exec_depend>
  <exec_depend>python3-pyarrow-pip</exec_depend>
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-pyuff-pip</exec_depend>
  <exec_depend>python3-nptdms-pip</exec_depend>
  <exec_depend>python3-asammdf-pip</exec_depend>
  <exec_depend>python3-soundfile</exec_depend>
  <exec_depend>python3-h5py</exec_depend>

  <!-- tests (extra test) -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>mcap-ros2-support</test_depend>
  <test_depend>python3-websockets</test_depend>
  <test_depend>python3-pytest-xdist</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-colcon-common-extensions</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
