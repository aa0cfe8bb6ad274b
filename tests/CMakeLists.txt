find_package(GTest REQUIRED)

# Shared test helpers and the gtest main that initialises glog.
add_library(groundcal_test_main STATIC test_main.cc test_util.cc)
target_link_libraries(groundcal_test_main PUBLIC groundcal GTest::gtest glog::glog gflags)
target_include_directories(groundcal_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/problems)
target_compile_definitions(groundcal_test_main PUBLIC
  GROUNDCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  GROUNDCAL_CLI="$<TARGET_FILE:groundcal_cli>")

# Every tests/*_test.cc is one test executable, registered with CTest.
file(GLOB GROUNDCAL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(source ${GROUNDCAL_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE groundcal_test_main opencv_core opencv_imgproc
    opencv_calib3d opencv_imgcodecs nlohmann_json::nlohmann_json Ceres::ceres)
  target_compile_options(${name} PRIVATE ${GROUNDCAL_WARNINGS})
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endforeach()

# Shell-driven tests of the command line and of find_package(groundcal).
file(GLOB GROUNDCAL_SHELL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.sh)
foreach(script ${GROUNDCAL_SHELL_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME ${name} COMMAND bash ${script} $<TARGET_FILE:groundcal_cli> ${PROJECT_SOURCE_DIR}
    ${CMAKE_BINARY_DIR})
endforeach()
