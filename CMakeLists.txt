cmake_minimum_required(VERSION 3.20)
project(groundcal VERSION 0.1.0 LANGUAGES CXX)

option(GROUNDCAL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GROUNDCAL_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(GROUNDCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GROUNDCAL_FUZZ "Build the libFuzzer harnesses (clang; fuzz/README.md, scripts/fuzz)" OFF)
option(GROUNDCAL_BUILD_PYTHON "Build the Python module groundcal (pybind11; python/README.md)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(GROUNDCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
  # Under AddressSanitizer Eigen stops assuming that glibc's malloc is 16-byte aligned and
  # switches to its own aligned allocator; the uninstrumented Ceres library keeps plain
  # malloc/free, and Eigen's inline allocation code shared across that boundary then frees
  # memory the other way than it was allocated. Keep Eigen's usual (glibc x86-64) choice.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
if(GROUNDCAL_FUZZ)
  # The library and everything else instrumented for libFuzzer's coverage, under the same
  # sanitizers (and the same Eigen choice) as GROUNDCAL_SANITIZE; the harnesses in fuzz/ link
  # libFuzzer itself.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d imgcodecs videoio ximgproc)
find_package(nlohmann_json 3 REQUIRED)
find_package(gflags REQUIRED)
find_package(glog REQUIRED)
find_package(Ceres 2.1 REQUIRED)

set(GROUNDCAL_WARNINGS -Wall -Wextra -Wpedantic)

# --- the library: one target per layer, so that the linker enforces the arrows -------------
# docs/architecture.md draws them. Each layer is a static library; groundcal::groundcal (an
# interface target) is all of them, for find_package users.
set(GROUNDCAL_PUBLIC_INCLUDE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
function(groundcal_layer name)
  add_library(${name} STATIC ${ARGN})
  add_library(groundcal::${name} ALIAS ${name})
  target_include_directories(${name} PUBLIC ${GROUNDCAL_PUBLIC_INCLUDE})
  target_compile_options(${name} PRIVATE ${GROUNDCAL_WARNINGS})
endfunction()

# Geometry: camera and undistortion, pose, projection, line fits, the closed form, height from a
# row, metrics. Knows nothing of Ceres, JSON or files.
file(GLOB GROUNDCAL_CORE_SOURCES CONFIGURE_DEPENDS src/core/*.cc)
groundcal_layer(groundcal_core ${GROUNDCAL_CORE_SOURCES})
target_include_directories(groundcal_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/core)
target_link_libraries(groundcal_core PUBLIC Eigen3::Eigen PRIVATE opencv_core opencv_calib3d)

# Formats: the JSON readers and writers (nlohmann private) and OpenCV's camera files.
file(GLOB GROUNDCAL_IO_SOURCES CONFIGURE_DEPENDS src/io/*.cc)
groundcal_layer(groundcal_io ${GROUNDCAL_IO_SOURCES})
target_include_directories(groundcal_io PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/io)
target_link_libraries(groundcal_io PUBLIC groundcal_core
  PRIVATE opencv_core nlohmann_json::nlohmann_json)

# Simulation: road profiles, the vehicle, scenarios (read through the formats layer's JSON
# cursor), observations, the checkerboard session.
file(GLOB GROUNDCAL_SIM_SOURCES CONFIGURE_DEPENDS src/sim/*.cc)
groundcal_layer(groundcal_sim ${GROUNDCAL_SIM_SOURCES})
target_include_directories(groundcal_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/io)
target_link_libraries(groundcal_sim PUBLIC groundcal_core
  PRIVATE groundcal_io nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)

# The OpenCV baselines (calib3d): static checkerboard calibration and per-frame PnP.
file(GLOB GROUNDCAL_BASELINES_SOURCES CONFIGURE_DEPENDS src/baselines/*.cc)
groundcal_layer(groundcal_baselines ${GROUNDCAL_BASELINES_SOURCES})
target_include_directories(groundcal_baselines PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/core)
target_link_libraries(groundcal_baselines PUBLIC groundcal_core
  PRIVATE opencv_core opencv_calib3d)

# Refinement: the Ceres side (problems/), Ceres private.
file(GLOB GROUNDCAL_REFINE_SOURCES CONFIGURE_DEPENDS problems/*.cc)
groundcal_layer(groundcal_refine ${GROUNDCAL_REFINE_SOURCES})
target_include_directories(groundcal_refine PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/problems)
target_link_libraries(groundcal_refine PUBLIC groundcal_core PRIVATE Ceres::ceres glog::glog)

# Images: the detector (segments, vanishing points, association, sub-pixel edges, frame
# selection, chessboard corners) and the image sources (files, folders, video). OpenCV private.
file(GLOB GROUNDCAL_IMAGE_SOURCES CONFIGURE_DEPENDS src/image/*.cc)
groundcal_layer(groundcal_image ${GROUNDCAL_IMAGE_SOURCES})
target_include_directories(groundcal_image PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/image)
target_link_libraries(groundcal_image PUBLIC groundcal_core
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d opencv_videoio opencv_ximgproc)

set(GROUNDCAL_LAYERS groundcal_core groundcal_io groundcal_sim groundcal_image
  groundcal_baselines groundcal_refine)

# Evaluation: a result joined to the dataset's truth, statistics, CSV and Markdown tables (the
# command line and the benchmarks share them).
file(GLOB GROUNDCAL_EVAL_SOURCES CONFIGURE_DEPENDS src/eval/*.cc)
if(GROUNDCAL_EVAL_SOURCES)
  groundcal_layer(groundcal_eval ${GROUNDCAL_EVAL_SOURCES})
  # io for WriteFileAtomically (output_file.h): a table replaces its file whole.
  target_link_libraries(groundcal_eval PUBLIC groundcal_core PRIVATE groundcal_io)
  list(APPEND GROUNDCAL_LAYERS groundcal_eval)
endif()

# All of it: the one target that find_package(groundcal) users link.
add_library(groundcal INTERFACE)
add_library(groundcal::groundcal ALIAS groundcal)
target_link_libraries(groundcal INTERFACE ${GROUNDCAL_LAYERS})
set_target_properties(groundcal PROPERTIES EXPORT_NAME groundcal)

# --- the command line --------------------------------------------------------
file(GLOB GROUNDCAL_CLI_SOURCES CONFIGURE_DEPENDS tools/*.cc tools/groundcal/*.cc)
add_executable(groundcal_cli ${GROUNDCAL_CLI_SOURCES})
set_target_properties(groundcal_cli PROPERTIES OUTPUT_NAME groundcal)
target_link_libraries(groundcal_cli PRIVATE groundcal gflags glog::glog)
target_compile_options(groundcal_cli PRIVATE ${GROUNDCAL_WARNINGS})
target_compile_definitions(groundcal_cli PRIVATE GROUNDCAL_VERSION="${PROJECT_VERSION}"
  GROUNDCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# --- install and package config ----------------------------------------------
install(TARGETS groundcal ${GROUNDCAL_LAYERS} EXPORT groundcalTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS groundcal_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(PROGRAMS tools/report/report_plots.py DESTINATION ${CMAKE_INSTALL_DATADIR}/groundcal)
install(DIRECTORY include/groundcal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT groundcalTargets NAMESPACE groundcal:: FILE groundcalTargets.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/groundcal)
configure_package_config_file(cmake/groundcalConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/groundcalConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/groundcal)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/groundcalConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/groundcalConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/groundcalConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/groundcal)

if(GROUNDCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GROUNDCAL_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
add_subdirectory(fuzz)
if(GROUNDCAL_BUILD_PYTHON)
  if(GROUNDCAL_FUZZ)
    message(STATUS "groundcal: the Python module is not built for fuzzing")
  else()
    # Under GROUNDCAL_SANITIZE the module is instrumented too and only its lifetime tests run,
    # in an interpreter with the sanitizer's runtime preloaded (python/CMakeLists.txt).
    add_subdirectory(python)
  endif()
endif()
