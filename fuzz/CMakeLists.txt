# Fuzzing (fuzz/README.md). One harness per reader and one for the solve path; each is a file
# <harness>_fuzzer.cc that defines LLVMFuzzerTestOneInput and builds
#  - with GROUNDCAL_FUZZ (clang): a libFuzzer binary <harness>_fuzzer, the library instrumented
#    by the top-level option (scripts/fuzz builds and runs them in build-fuzz/);
#  - with the tests: a plain executable fuzz_<harness>_replay (replay_main.cc) that CTest runs
#    over the saved crashes of tests/data/fuzz/<harness>/ and a few seeds, in every ctest run
#    and in the sanitizer pass of scripts/test.
# solve_fuzzer.cc builds a second fuzzer, solve_structured, with the structure-aware mutator of
# datasets (dataset_mutator.cc, dataset_edits.cc).
if(NOT GROUNDCAL_FUZZ AND NOT GROUNDCAL_BUILD_TESTS)
  return()
endif()
set(GROUNDCAL_FUZZ_HARNESSES dataset result scenario camera target solve track image)

add_library(groundcal_fuzz_common STATIC fuzz_common.cc)
# OpenCV for the harnesses that draw (result), detect (target) or hold images (image).
target_link_libraries(groundcal_fuzz_common PUBLIC groundcal glog::glog opencv_core opencv_imgproc)
target_include_directories(groundcal_fuzz_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(groundcal_fuzz_common PRIVATE ${GROUNDCAL_WARNINGS})

# What every harness, replay and the seed writer link.
function(groundcal_fuzz_target target)
  target_link_libraries(${target} PRIVATE groundcal_fuzz_common)
  target_compile_options(${target} PRIVATE ${GROUNDCAL_WARNINGS})
endfunction()

if(GROUNDCAL_FUZZ)
  # Comparison tracing (trace-cmp) in the Ceres side, whose autodiff is Eigen's unrolled loops
  # over Jets, took a third of the solve harness's time (perf) and guides the mutations in
  # nothing there; the edges of that code still count as coverage.
  target_compile_options(groundcal_refine PRIVATE -fno-sanitize-coverage=trace-cmp)
  set(fuzzers)
  foreach(harness ${GROUNDCAL_FUZZ_HARNESSES})
    add_executable(${harness}_fuzzer ${harness}_fuzzer.cc)
    list(APPEND fuzzers ${harness}_fuzzer)
  endforeach()
  add_executable(solve_structured_fuzzer solve_fuzzer.cc dataset_mutator.cc dataset_edits.cc)
  target_link_libraries(solve_structured_fuzzer PRIVATE nlohmann_json::nlohmann_json)
  list(APPEND fuzzers solve_structured_fuzzer)
  foreach(fuzzer ${fuzzers})
    groundcal_fuzz_target(${fuzzer})
    target_link_options(${fuzzer} PRIVATE -fsanitize=fuzzer)
  endforeach()
  # The seed corpus, from the shipped examples (make_seeds.cc).
  add_executable(groundcal_fuzz_seeds make_seeds.cc)
  groundcal_fuzz_target(groundcal_fuzz_seeds)
  target_link_libraries(groundcal_fuzz_seeds PRIVATE opencv_core opencv_imgcodecs opencv_imgproc
    nlohmann_json::nlohmann_json)
  add_custom_target(groundcal_fuzzers DEPENDS ${fuzzers} groundcal_fuzz_seeds)
  # A fuzz build is for the harnesses: the command line is built only when asked for.
  set_target_properties(groundcal_cli PROPERTIES EXCLUDE_FROM_ALL ON)
endif()

if(GROUNDCAL_BUILD_TESTS)
  set(data ${PROJECT_SOURCE_DIR}/tests/data)
  set(regressions ${data}/fuzz)
  # What each replay runs besides tests/data/fuzz/<harness>/.
  set(replay_dataset ${data}/good ${data}/bad ${PROJECT_SOURCE_DIR}/datasets/examples)
  set(replay_result)
  set(replay_scenario ${PROJECT_SOURCE_DIR}/datasets/scenarios)
  set(replay_camera ${data}/cameras)
  if(EXISTS /usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml)
    list(APPEND replay_camera /usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml)
  endif()
  # The target files that the tests read (good and bad) besides the seeds.
  set(replay_target ${data}/bad-targets)
  set(replay_solve ${data}/good)
  set(replay_track ${data}/good ${PROJECT_SOURCE_DIR}/datasets/examples)
  set(replay_image)
  # Under the sanitizers (scripts/test --sanitize), an allocation over 2 GB aborts: no input of
  # these sizes needs one (libFuzzer's runs have -malloc_limit_mb). Ignored by the plain build.
  set(replay_environment
    "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:max_allocation_size_mb=2048")
  foreach(harness ${GROUNDCAL_FUZZ_HARNESSES})
    add_executable(fuzz_${harness}_replay ${harness}_fuzzer.cc replay_main.cc)
    groundcal_fuzz_target(fuzz_${harness}_replay)
    add_test(NAME fuzz_${harness}_replay
      COMMAND fuzz_${harness}_replay --max-seconds=5 ${regressions}/${harness} ${replay_${harness}})
    set_tests_properties(fuzz_${harness}_replay PROPERTIES ENVIRONMENT "${replay_environment}")
  endforeach()
  # The mutator itself: mutants of the solve regressions and of the good dataset through the
  # solve harness (a saved mutant that fails is in fuzz-last-mutant of the build's fuzz folder).
  add_executable(fuzz_solve_structured_replay solve_fuzzer.cc dataset_mutator.cc
    dataset_edits.cc replay_main.cc)
  groundcal_fuzz_target(fuzz_solve_structured_replay)
  target_link_libraries(fuzz_solve_structured_replay PRIVATE nlohmann_json::nlohmann_json)
  add_test(NAME fuzz_solve_structured_replay
    COMMAND fuzz_solve_structured_replay --max-seconds=5 --mutate=40 ${data}/good/minimal.json
            ${regressions}/solve
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(fuzz_solve_structured_replay PROPERTIES ENVIRONMENT "${replay_environment}")
endif()
