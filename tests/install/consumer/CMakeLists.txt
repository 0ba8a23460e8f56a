# A user's project: finds the installed package and links the umbrella target.
cmake_minimum_required(VERSION 3.25)
project(apprentice_consumer CXX)
find_package(apprentice 0.1 REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE apprentice::apprentice)
