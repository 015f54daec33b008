# A project outside flexarm that uses the installed package (tests/consumer/consumer_test.sh).
cmake_minimum_required(VERSION 3.25)
project(flexarm_consumer LANGUAGES CXX)
find_package(flexarm 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE flexarm::flexarm)
