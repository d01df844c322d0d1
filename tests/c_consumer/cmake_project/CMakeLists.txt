# SPDX-License-Identifier: Apache-2.0
# A downstream CMake project using the installed package: find_package(bimproj).
cmake_minimum_required(VERSION 3.16)
project(bimproj_consumer C)
find_package(bimproj 0.1 REQUIRED)
add_executable(consumer ../main.c)
target_link_libraries(consumer PRIVATE bimproj::bimproj)
