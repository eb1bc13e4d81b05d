# Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
# libFuzzer targets, one per parser (configure with `cmake --preset fuzz`,
# run with scripts/fuzz.sh). Only the sources the readers need are rebuilt
# with coverage instrumentation, so that the fuzz build stays small.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "REGCAL_BUILD_FUZZERS needs clang (libFuzzer); use `cmake --preset fuzz`")
endif()

set(REGCAL_SRC ${PROJECT_SOURCE_DIR}/src/regcal)
file(GLOB fuzz_io_sources CONFIGURE_DEPENDS
  ${REGCAL_SRC}/io/*.cc ${REGCAL_SRC}/core/*.cc ${REGCAL_SRC}/camera/*.cc)
list(FILTER fuzz_io_sources EXCLUDE REGEX "(_test|_main|scene_loader)\\.cc$")
list(APPEND fuzz_io_sources ${REGCAL_SRC}/region/triangle_mesh.cc)

add_library(regcal_fuzz_io STATIC ${fuzz_io_sources})
target_compile_options(regcal_fuzz_io PUBLIC -fsanitize=fuzzer-no-link)
target_include_directories(regcal_fuzz_io PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
target_include_directories(regcal_fuzz_io SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS})
target_compile_definitions(regcal_fuzz_io PUBLIC ${PCL_DEFINITIONS})
target_link_libraries(regcal_fuzz_io
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS} ${PCL_LIBRARIES} nlohmann_json::nlohmann_json yaml-cpp
  Ceres::ceres)

set(REGCAL_FUZZ_TARGETS
  pcd ply_cloud ply_mesh kitti_bin camera_json ocam calib_anything calibration_json scene_yaml
  mask)
add_custom_target(regcal_fuzzers)
foreach(target ${REGCAL_FUZZ_TARGETS})
  add_executable(fuzz_${target} fuzz_${target}.cc)
  target_link_libraries(fuzz_${target} PRIVATE regcal_fuzz_io)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  add_dependencies(regcal_fuzzers fuzz_${target})
endforeach()
