# The Python module: one extension (_apprentice) built from the .cc files of
# src/, one per area, plus the pure-Python package files of apprentice/, laid
# out together at ${PROJECT_BINARY_DIR}/python/apprentice/ so that
#   PYTHONPATH=build/release/python /usr/bin/python3 -c "import apprentice.hmm"
# works straight from the build. The presets set Python_EXECUTABLE to Debian's
# /usr/bin/python3 (the python3 first on PATH may be another interpreter,
# without Debian's numpy and pytest).
find_package(Python 3.9 COMPONENTS Interpreter Development.Module)
# Python found first: pybind11's config then uses the same interpreter (FindPython mode).
if(Python_FOUND)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "pybind11 or Python not found: the Python module is not built")
  return()
endif()

set(APPRENTICE_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/apprentice)

# One .cc per area, each defining one `void BindX(pybind11::module_&)` declared
# in src/bindings.h and called from src/module.cc.
# NO_EXTRAS: no link-time optimisation of the whole library into the module
# (minutes of linking on 2 cores for no measurable gain: the kernels are in
# the already optimised static libraries).
pybind11_add_module(apprentice_python MODULE NO_EXTRAS
  src/module.cc
  src/core.cc
  src/hmm.cc
  src/arrays.cc
  src/dataset.cc
  src/features.cc
  src/engine.cc
  src/recognition.cc
  src/recognition_streams.cc
  src/pbd.cc)
set_target_properties(apprentice_python PROPERTIES
  OUTPUT_NAME _apprentice
  LIBRARY_OUTPUT_DIRECTORY ${APPRENTICE_PYTHON_DIR})
target_link_libraries(apprentice_python PRIVATE apprentice::apprentice apprentice_options)

# The package's Python files and type stubs, copied next to the extension.
set(APPRENTICE_PYTHON_FILES
  apprentice/__init__.py
  apprentice/__init__.pyi
  apprentice/hmm.py
  apprentice/hmm.pyi
  apprentice/dataset.py
  apprentice/features.py
  apprentice/models.py
  apprentice/recognition.py
  apprentice/pbd.py
  apprentice/dataset.pyi
  apprentice/features.pyi
  apprentice/models.pyi
  apprentice/recognition.pyi
  apprentice/pbd.pyi
  apprentice/py.typed)
set(_copied)
foreach(f ${APPRENTICE_PYTHON_FILES})
  get_filename_component(_name ${f} NAME)
  add_custom_command(OUTPUT ${APPRENTICE_PYTHON_DIR}/${_name}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f}
                             ${APPRENTICE_PYTHON_DIR}/${_name}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f} VERBATIM)
  list(APPEND _copied ${APPRENTICE_PYTHON_DIR}/${_name})
endforeach()
add_custom_target(apprentice_python_files ALL DEPENDS ${_copied})
add_dependencies(apprentice_python apprentice_python_files)

# The pytest suite, as one ctest test. Release-type builds only: a sanitized
# module does not load into the unsanitized interpreter (the asan preset turns
# APPRENTICE_BUILD_PYTHON off anyway). No cache or bytecode is written into the
# source tree.
if(APPRENTICE_BUILD_TESTS AND NOT APPRENTICE_SANITIZE)
  add_test(NAME python-pytest
           COMMAND ${Python_EXECUTABLE} -B -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python-pytest PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;APPRENTICE_SOURCE_DIR=${PROJECT_SOURCE_DIR};APPRENTICE_BUILD_DIR=${PROJECT_BINARY_DIR};OMP_NUM_THREADS=2"
    LABELS quick TIMEOUT 300)
endif()
