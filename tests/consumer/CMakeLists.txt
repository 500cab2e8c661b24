# A tiny application that uses an installed hulltrack the way an outside project would.
cmake_minimum_required(VERSION 3.25)
project(hulltrack_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(hulltrack REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE hulltrack::hulltrack)
