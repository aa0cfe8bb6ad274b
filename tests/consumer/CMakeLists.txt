# A project outside the groundcal tree that uses the installed library through find_package.
cmake_minimum_required(VERSION 3.20)
project(groundcal_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(groundcal 0.1 REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE groundcal::groundcal)
