# The Python module `mcpc` (pybind11 and Python from Debian: pybind11-dev, python3-dev). Built
# into <build>/python/, installed into <prefix>/lib/python3/dist-packages (Debian's python3
# finds it there for prefix /usr; otherwise set PYTHONPATH, see README "Python").
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python for the mcpc module and tests")
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(NOT Python3_FOUND)
  message(STATUS "mcpc: Python 3 development files not found, the Python module is not built")
  return()
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND AND MCPC_REQUIRE_ALL)
  message(FATAL_ERROR "mcpc: MCPC_REQUIRE_ALL and pybind11 not found (pybind11-dev; or "
                      "MCPC_WITH_PYTHON=OFF)")
endif()
if(NOT pybind11_FOUND)
  message(STATUS "mcpc: pybind11 not found (pybind11-dev), the Python module is not built")
  return()
endif()
# NO_EXTRAS: without pybind11's -flto (an LTO link of the module on every build, serial, for a
# binding layer whose calls go into the already optimized libraries) and without stripping.
pybind11_add_module(mcpc_python MODULE NO_EXTRAS mcpc_python.cpp)
set_target_properties(mcpc_python PROPERTIES OUTPUT_NAME mcpc
                                             LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(mcpc_python PRIVATE mcpc::mcpc mcpc_warnings)
if(TARGET mcpc_mujoco)
  target_link_libraries(mcpc_python PRIVATE mcpc_mujoco)
  target_compile_definitions(mcpc_python PRIVATE MCPC_PYTHON_HUMANOID=1)
endif()
set(MCPC_PYTHON_INSTALL_DIR lib/python3/dist-packages)
install(TARGETS mcpc_python LIBRARY DESTINATION ${MCPC_PYTHON_INSTALL_DIR})
message(STATUS "mcpc: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION})")
