find_package(benchmark REQUIRED)

file(GLOB GROUNDCAL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_benchmark.cc)
foreach(source ${GROUNDCAL_BENCH_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE groundcal benchmark::benchmark opencv_core opencv_calib3d)
  target_compile_options(${name} PRIVATE ${GROUNDCAL_WARNINGS})
endforeach()
