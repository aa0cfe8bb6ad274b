# The Python module `groundcal` (pybind11): the package folder <build>/python/groundcal holds the
# extension _groundcal and the pure-Python __init__.py, so that PYTHONPATH=<build>/python imports
# it from the build tree; `cmake --install` puts the same folder into the interpreter's
# site-packages (GROUNDCAL_PYTHON_INSTALL_DIR).

# Debian's interpreter, whose numpy and pytest the module and its tests use (python3-numpy,
# python3-pytest), unless the user names another with -DPython3_EXECUTABLE.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The interpreter of the Python module")
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG REQUIRED)

file(GLOB GROUNDCAL_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
# NO_EXTRAS: no link-time optimisation (its serial link warns, and the library is not LTO).
pybind11_add_module(groundcal_python MODULE NO_EXTRAS ${GROUNDCAL_PYTHON_SOURCES})
set(GROUNDCAL_PYTHON_PACKAGE ${CMAKE_BINARY_DIR}/python/groundcal)
set_target_properties(groundcal_python PROPERTIES OUTPUT_NAME _groundcal
  LIBRARY_OUTPUT_DIRECTORY ${GROUNDCAL_PYTHON_PACKAGE})
target_link_libraries(groundcal_python PRIVATE groundcal opencv_core)
target_include_directories(groundcal_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(groundcal_python PRIVATE ${GROUNDCAL_WARNINGS})
target_compile_definitions(groundcal_python PRIVATE GROUNDCAL_VERSION="${PROJECT_VERSION}")

# The package's Python files beside the extension (copied again whenever one changes).
set(GROUNDCAL_PYTHON_FILES __init__.py _groundcal.pyi py.typed)
foreach(f ${GROUNDCAL_PYTHON_FILES})
  configure_file(groundcal/${f} ${GROUNDCAL_PYTHON_PACKAGE}/${f} COPYONLY)
endforeach()

# The interpreter's own site-packages (sysconfig's platlib: /usr/local/lib/python3.11/dist-packages
# for Debian's), relative to the install prefix when it lies under it, so that
# `cmake --install --prefix P` puts the package under P too; otherwise the prefix's
# lib/pythonX.Y/site-packages.
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('platlib'))"
  OUTPUT_VARIABLE GROUNDCAL_PYTHON_PLATLIB OUTPUT_STRIP_TRAILING_WHITESPACE)
file(RELATIVE_PATH GROUNDCAL_PYTHON_RELATIVE "${CMAKE_INSTALL_PREFIX}" "${GROUNDCAL_PYTHON_PLATLIB}")
if(GROUNDCAL_PYTHON_PLATLIB AND NOT GROUNDCAL_PYTHON_RELATIVE MATCHES "^\\.\\.")
  set(GROUNDCAL_PYTHON_DEFAULT_DIR "${GROUNDCAL_PYTHON_RELATIVE}")
else()
  set(GROUNDCAL_PYTHON_DEFAULT_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages")
endif()
set(GROUNDCAL_PYTHON_INSTALL_DIR "${GROUNDCAL_PYTHON_DEFAULT_DIR}" CACHE PATH
  "Where cmake --install puts the groundcal Python package (relative: to the install prefix)")
install(TARGETS groundcal_python LIBRARY DESTINATION ${GROUNDCAL_PYTHON_INSTALL_DIR}/groundcal)
foreach(f ${GROUNDCAL_PYTHON_FILES})
  install(FILES ${GROUNDCAL_PYTHON_PACKAGE}/${f} DESTINATION ${GROUNDCAL_PYTHON_INSTALL_DIR}/groundcal)
endforeach()

if(GROUNDCAL_BUILD_TESTS AND GROUNDCAL_SANITIZE)
  # The sanitized module in Debian's uninstrumented interpreter: AddressSanitizer's runtime has
  # to be loaded first (LD_PRELOAD), and libstdc++ with it (the interpreter does not link it, and
  # without it ASan's interceptor of C++ throws finds nothing: "CHECK failed ... real___cxa_throw"
  # at the first exception); the interpreter's own allocations at exit are not leaks of ours
  # (detect_leaks=0); -s so that a report reaches the log (pytest's capture dies with the abort).
  # Only the lifetime sequences run here (seconds), the rest of the suite in the Release build.
  foreach(lib libasan.so libstdc++.so)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${lib}
      OUTPUT_VARIABLE path OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND GROUNDCAL_ASAN_PRELOAD ${path})
  endforeach()
  string(REPLACE ";" ":" GROUNDCAL_ASAN_PRELOAD "${GROUNDCAL_ASAN_PRELOAD}")
  add_test(NAME python_lifetimes_asan
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python
      LD_PRELOAD=${GROUNDCAL_ASAN_PRELOAD} ASAN_OPTIONS=detect_leaks=0:abort_on_error=1
      UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
      ${Python3_EXECUTABLE} -m pytest -q -s -p no:cacheprovider
      ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_lifetimes.py)
elseif(GROUNDCAL_BUILD_TESTS)
  # pytest on the module in the build tree; the tests run the command line too (GROUNDCAL_CLI).
  add_test(NAME python_module
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python
      GROUNDCAL_CLI=$<TARGET_FILE:groundcal_cli> GROUNDCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR}
      ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
endif()
