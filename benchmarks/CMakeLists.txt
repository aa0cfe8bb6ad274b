find_package(benchmark REQUIRED)

# Speed: the Google Benchmark targets, each its own executable ...
set(GROUNDCAL_SPEED_SOURCES closed_form_benchmark.cc refine_benchmark.cc)
# tests/fixtures: the worked example that the tests use too.
foreach(source ${GROUNDCAL_SPEED_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE groundcal benchmark::benchmark opencv_core opencv_calib3d)
  target_compile_options(${name} PRIVATE ${GROUNDCAL_WARNINGS})
endforeach()
# ... and all of them in one run, with the ratios to OpenCV (speed.cc).
add_executable(speed speed.cc ${GROUNDCAL_SPEED_SOURCES})
target_compile_definitions(speed PRIVATE GROUNDCAL_SPEED_REPORT)
target_include_directories(speed PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(speed PRIVATE groundcal benchmark::benchmark opencv_core opencv_calib3d)
target_compile_options(speed PRIVATE ${GROUNDCAL_WARNINGS})

# The image front end: detect on a rendered road frame, next to OpenCV's LSD.
add_executable(detect_benchmark detect_benchmark.cc)
target_compile_definitions(detect_benchmark PRIVATE GROUNDCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(detect_benchmark PRIVATE groundcal benchmark::benchmark opencv_core
  opencv_imgproc opencv_imgcodecs opencv_ximgproc)
target_compile_options(detect_benchmark PRIVATE ${GROUNDCAL_WARNINGS})

# The online calibrator's Update: median and 99th percentile per frame.
add_executable(track_benchmark track_benchmark.cc)
target_compile_definitions(track_benchmark PRIVATE GROUNDCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(track_benchmark PRIVATE groundcal benchmark::benchmark)
target_compile_options(track_benchmark PRIVATE ${GROUNDCAL_WARNINGS})

# Accuracy: the paper's experiments and their extensions (CSV + Markdown; plot.py draws).
add_library(groundcal_bench_support STATIC bench_support.cc)
target_compile_definitions(groundcal_bench_support PRIVATE
                           GROUNDCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(groundcal_bench_support PUBLIC groundcal gflags glog::glog)
target_compile_options(groundcal_bench_support PRIVATE ${GROUNDCAL_WARNINGS})
foreach(name paper_experiment undulating_road efficiency)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE groundcal_bench_support gflags glog::glog)
  target_compile_options(${name} PRIVATE ${GROUNDCAL_WARNINGS})
endforeach()

if(GROUNDCAL_BUILD_TESTS)
  add_test(NAME bench_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench_test.sh
    ${CMAKE_CURRENT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
endif()
