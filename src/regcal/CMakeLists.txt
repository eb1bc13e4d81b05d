# Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
# One library; each folder is a module with its sources and its *_test.cc
# files side by side; one test binary per module.
set(REGCAL_MODULES core camera region moments solver fusion io synth tools)

set(REGCAL_SOURCES)
foreach(module ${REGCAL_MODULES})
  file(GLOB module_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cc)
  list(FILTER module_sources EXCLUDE REGEX "(_test|_main)\\.cc$")
  list(APPEND REGCAL_SOURCES ${module_sources})
endforeach()

add_library(regcal STATIC ${REGCAL_SOURCES})
target_include_directories(regcal PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(regcal
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE Ceres::ceres ${PCL_LIBRARIES} nlohmann_json::nlohmann_json yaml-cpp)
target_include_directories(regcal SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_include_directories(regcal SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(regcal PRIVATE ${PCL_DEFINITIONS})

add_executable(regcal_cli tools/regcal_main.cc)
set_target_properties(regcal_cli PROPERTIES OUTPUT_NAME regcal
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(regcal_cli PRIVATE regcal CLI11::CLI11)

if(REGCAL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  foreach(module ${REGCAL_MODULES})
    file(GLOB module_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cc)
    if(module_tests)
      add_executable(${module}_test ${module_tests})
      target_link_libraries(${module}_test PRIVATE regcal GTest::gtest GTest::gtest_main
        Ceres::ceres ${PCL_LIBRARIES} nlohmann_json::nlohmann_json yaml-cpp)
      target_include_directories(${module}_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
      target_compile_definitions(${module}_test PRIVATE
        REGCAL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
        REGCAL_CLI="$<TARGET_FILE:regcal_cli>")
      set_target_properties(${module}_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
      add_dependencies(${module}_test regcal_cli)
      gtest_discover_tests(${module}_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
    endif()
  endforeach()
endif()
