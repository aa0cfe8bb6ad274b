find_package(GTest REQUIRED)

# Shared test helpers and the gtest main that initialises glog. They need the geometry alone.
add_library(groundcal_test_main STATIC test_main.cc test_util.cc)
target_link_libraries(groundcal_test_main PUBLIC groundcal_core GTest::gtest glog::glog gflags)
target_include_directories(groundcal_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/problems)
target_compile_definitions(groundcal_test_main PUBLIC
  GROUNDCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  GROUNDCAL_CLI="$<TARGET_FILE:groundcal_cli>")

# The layers each test links: a module's tests link its layer and what that layer may use, no
# more, so that a layer which reaches past its arrows (geometry calling Ceres, say) fails to link
# here. Tests not listed link everything (groundcal). docs/architecture.md draws the arrows.
set(GROUNDCAL_CORE_TESTS noise_test)
set(GROUNDCAL_IO_TESTS geometry_test closed_form_test degenerate_test dataset_io_test result_io_test
  output_file_test target_io_test camera_files_test camera_io_test yaml_shape_test
  calibration_file_test track_io_test export_test)
set(GROUNDCAL_SIM_TESTS road_test simulator_test simulator_scenario_test render_test render_keys_test
  render_targets_test)
set(GROUNDCAL_EVAL_TESTS evaluation_test tables_test)
# The image layer's tests (videoio for the videos they write).
set(GROUNDCAL_IMAGE_TESTS image_source_test)
set(GROUNDCAL_RESIDUAL_TESTS line_residuals_test point_residuals_test prior_residuals_test
  pose_models_test)
function(groundcal_test_layers name out)
  if(name IN_LIST GROUNDCAL_CORE_TESTS)
    set(${out} groundcal_core PARENT_SCOPE)
  elseif(name IN_LIST GROUNDCAL_IO_TESTS)
    set(${out} groundcal_io PARENT_SCOPE)
  elseif(name IN_LIST GROUNDCAL_SIM_TESTS)
    set(${out} groundcal_sim PARENT_SCOPE)
  elseif(name IN_LIST GROUNDCAL_IMAGE_TESTS)
    set(${out} groundcal_image opencv_videoio PARENT_SCOPE)
  elseif(name IN_LIST GROUNDCAL_EVAL_TESTS AND TARGET groundcal_eval)
    set(${out} groundcal_eval PARENT_SCOPE)
  elseif(name IN_LIST GROUNDCAL_RESIDUAL_TESTS)
    # The residual families are header-only functors on the geometry's templates.
    set(${out} groundcal_core Ceres::ceres PARENT_SCOPE)
  else()
    set(${out} groundcal opencv_core opencv_imgproc opencv_calib3d opencv_imgcodecs
      nlohmann_json::nlohmann_json Ceres::ceres PARENT_SCOPE)
  endif()
endfunction()

# Each layer linked whole (every object file, not only those a test happens to pull in) with
# nothing but what its target declares: a layer that uses a symbol of a layer or library beyond
# its arrows fails to link here.
foreach(layer ${GROUNDCAL_LAYERS})
  add_executable(${layer}_link_check layer_link_check.cc)
  target_link_libraries(${layer}_link_check PRIVATE -Wl,--whole-archive ${layer}
    -Wl,--no-whole-archive)
  target_compile_definitions(${layer}_link_check PRIVATE GROUNDCAL_LAYER="${layer}")
  add_test(NAME ${layer}_link_check COMMAND ${layer}_link_check)
endforeach()

# Every tests/*_test.cc is one test executable, registered with CTest.
file(GLOB GROUNDCAL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(source ${GROUNDCAL_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  groundcal_test_layers(${name} layers)
  add_executable(${name} ${source})
  # OpenCV is every test's own: they check the geometry against cv::projectPoints and friends.
  target_link_libraries(${name} PRIVATE groundcal_test_main ${layers} opencv_core opencv_imgproc
    opencv_calib3d opencv_imgcodecs)
  target_compile_options(${name} PRIVATE ${GROUNDCAL_WARNINGS})
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endforeach()

# calibrate_chessboard_test runs the command line.
target_compile_definitions(calibrate_chessboard_test PRIVATE
  GROUNDCAL_CLI="$<TARGET_FILE:groundcal_cli>")
add_dependencies(calibrate_chessboard_test groundcal_cli)

# Shell-driven tests of the command line, of find_package(groundcal) and of the layers' includes.
file(GLOB GROUNDCAL_SHELL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.sh)
foreach(script ${GROUNDCAL_SHELL_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME ${name} COMMAND bash ${script} $<TARGET_FILE:groundcal_cli> ${PROJECT_SOURCE_DIR}
    ${CMAKE_BINARY_DIR})
  # A shell test that cannot run here (out_of_memory_test under the sanitizers) exits 77.
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
endforeach()

# views_test draws hostile poses (issue 27): a drawing loop that never ends fails here, not CI's
# own limit (the test takes about a second of CPU; the limit is no speed figure, and is CTest's
# usual default: at nice 19 on the loaded 2-core machine the test took over 300 s).
set_tests_properties(views_test PROPERTIES TIMEOUT 1500)
