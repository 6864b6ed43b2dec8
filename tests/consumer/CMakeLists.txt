# A project outside vpod's tree, as a user would write it.
cmake_minimum_required(VERSION 3.25)
project(vpod_consumer LANGUAGES CXX)
find_package(vpod REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE vpod::engine)
