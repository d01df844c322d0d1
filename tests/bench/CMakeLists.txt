# SPDX-License-Identifier: Apache-2.0
# Benchmarks: each program bench_<name> prints ONE JSON object on stdout (tools/run-bench.sh
# collects them); Python benchmarks are tests/bench/bench_*.py with the same contract.
# Every benchmark measures its peers in the same run and reports medians.

# Planning: contact search over 1,000 elements (vs brute force) and the lab goal search.
add_executable(bench_planning bench_planning.cpp)
target_link_libraries(bench_planning PRIVATE bimproj_core_internal)
# Perception: plane segmentation (peers: PCL's plain SACSegmentation loop and its RegionGrowing, PCL linked here
# only) and BIM-SLAM alignment (peer: the same pair RANSAC on infinite planes).
find_package(PCL 1.10 QUIET COMPONENTS common segmentation filters features search kdtree)
if(PCL_FOUND)
  add_executable(bench_plane_segmentation bench_plane_segmentation.cpp bench_plane_pcl.cpp)
  target_include_directories(bench_plane_segmentation PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(bench_plane_segmentation PRIVATE bimproj_core_internal ${PCL_LIBRARIES})
  set_source_files_properties(bench_plane_pcl.cpp PROPERTIES COMPILE_OPTIONS "-w")
else()
  message(STATUS "PCL not found: bench_plane_segmentation not built")
endif()
add_executable(bench_alignment bench_alignment.cpp)
target_link_libraries(bench_alignment PRIVATE bimproj_core_internal)
# Re-localisation peers: PCL GICP and point-to-plane ICP, driven by bench_relocalization.py
# (not a bench_* program: it reads the driver's scan files). PCL linked here only.
find_package(PCL 1.10 QUIET COMPONENTS common filters kdtree search registration)
if(PCL_FOUND)
  add_executable(reloc_peer_pcl reloc_peer_pcl.cpp)
  target_include_directories(reloc_peer_pcl PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(reloc_peer_pcl PRIVATE ${PCL_LIBRARIES})
  target_compile_options(reloc_peer_pcl PRIVATE -w)
else()
  message(STATUS "PCL registration not found: reloc_peer_pcl not built (the benchmark reports the PCL peers skipped)")
endif()
# Layout renderer: 1920x1080, 50 items, offscreen EGL, read-back included (C API only).
# With the kms back end built, also shown through it when a DRM device is there (bimprojd_lib).
add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE bimproj bimprojd_lib)
# Closed-loop camera check: one check of a 1280x720 camera frame (C API only).
add_executable(bench_camera_check bench_camera_check.cpp)
target_link_libraries(bench_camera_check PRIVATE bimproj)
