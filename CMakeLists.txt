cmake_minimum_required(VERSION 3.20)
project(groundcal VERSION 0.1.0 LANGUAGES CXX)

option(GROUNDCAL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GROUNDCAL_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(GROUNDCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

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

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d imgcodecs)
find_package(nlohmann_json 3 REQUIRED)
find_package(gflags REQUIRED)
find_package(glog REQUIRED)
find_package(Ceres 2.1 REQUIRED)

set(GROUNDCAL_WARNINGS -Wall -Wextra -Wpedantic)

# --- the library -------------------------------------------------------------
add_library(groundcal
  src/camera.cc
  src/pose.cc
  src/projection.cc
  src/line_fit.cc
  src/closed_form.cc
  src/height_from_row.cc
  src/dataset_io.cc
  src/result_io.cc
  src/json_reader.cc
  src/road.cc
  src/simulator.cc
  src/metrics.cc
  src/solve.cc
  src/baselines.cc
  problems/refine.cc
)
add_library(groundcal::groundcal ALIAS groundcal)
target_include_directories(groundcal PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The Ceres side's headers (residuals, pose models) are internal: the library and its tests.
target_include_directories(groundcal PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/problems)
target_link_libraries(groundcal
  PUBLIC Eigen3::Eigen
  PRIVATE opencv_core opencv_imgproc opencv_calib3d nlohmann_json::nlohmann_json Ceres::ceres
    glog::glog)
target_compile_options(groundcal PRIVATE ${GROUNDCAL_WARNINGS})
set_target_properties(groundcal PROPERTIES EXPORT_NAME groundcal)

# --- the command line --------------------------------------------------------
add_executable(groundcal_cli tools/groundcal.cc)
set_target_properties(groundcal_cli PROPERTIES OUTPUT_NAME groundcal)
target_link_libraries(groundcal_cli PRIVATE groundcal gflags glog::glog)
target_compile_options(groundcal_cli PRIVATE ${GROUNDCAL_WARNINGS})

# --- install and package config ----------------------------------------------
install(TARGETS groundcal EXPORT groundcalTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS groundcal_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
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
