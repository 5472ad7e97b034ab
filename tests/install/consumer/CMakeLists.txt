# A project of a coevo user: builds against an installed coevo (find_package), nothing else.
cmake_minimum_required(VERSION 3.25)
project(coevo_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(coevo 0.1 CONFIG REQUIRED)

# An ask/tell loop in this process: the co-evolution asks pairs, Bullet evaluates them here.
add_executable(in_process in_process.cc)
target_link_libraries(in_process PRIVATE coevo::experiment coevo::optimizers coevo::eval)

# The same through a coevo server: ask, evaluate on the server, tell.
add_executable(through_server through_server.cc)
target_link_libraries(through_server PRIVATE coevo::client)
