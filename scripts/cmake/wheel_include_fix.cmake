# Injected by scripts/setup.sh with -DCMAKE_PROJECT_INCLUDE; never used by colcon on a
# real Jazzy install, so msg_defs/CMakeLists.txt stays a plain ament package.
#
# The ROS 2 Jazzy wheels on PyPI were built in a manylinux image: their exported
# *__rosidl_generator_py targets list /opt/python/cp311-cp311/include/python3.11 (and
# numpy's include dir there) in INTERFACE_INCLUDE_DIRECTORIES. That folder does not
# exist here, and CMake refuses to generate. At the end of configure (deferred, when
# every find_package has run) each such path of an imported target is replaced by this
# interpreter's own Python and numpy include folders.

function(_trackvib_replace_wheel_includes)
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" -c
            "import sysconfig, numpy; print(sysconfig.get_paths()['include'] + ';' + numpy.get_include())"
    OUTPUT_VARIABLE _local_includes OUTPUT_STRIP_TRAILING_WHITESPACE
    RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "wheel_include_fix: cannot ask ${Python3_EXECUTABLE} for its include folders")
  endif()
  get_property(_targets DIRECTORY "${CMAKE_SOURCE_DIR}" PROPERTY IMPORTED_TARGETS)
  set(_fixed 0)
  foreach(_target IN LISTS _targets)
    get_target_property(_includes ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT _includes OR NOT _includes MATCHES "/opt/python/")
      continue()
    endif()
    list(FILTER _includes EXCLUDE REGEX "^/opt/python/")
    list(APPEND _includes ${_local_includes})
    list(REMOVE_DUPLICATES _includes)
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_includes}")
    math(EXPR _fixed "${_fixed} + 1")
  endforeach()
  message(STATUS "wheel_include_fix: replaced /opt/python include folders in ${_fixed} imported targets")
endfunction()

cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL _trackvib_replace_wheel_includes)
