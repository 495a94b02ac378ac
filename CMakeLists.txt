cmake_minimum_required(VERSION 3.20)
project(granular_shear VERSION 0.7.3 LANGUAGES CXX)

# The simulator's version enters the pipeline's run hash: bump it whenever a
# change alters results.
set(GRANULAR_VERSION "${PROJECT_VERSION}")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)

# -march=native lets the compiler use the vector units of the machine that
# builds; a binary built so may not start on an older CPU. Portable builds
# (packages, clusters with mixed nodes) configure with -DGRANULAR_NATIVE=OFF.
option(GRANULAR_NATIVE "Optimise for the building machine's CPU (-march=native)" ON)
pkg_check_modules(TOMLPLUSPLUS REQUIRED IMPORTED_TARGET tomlplusplus)

# `git describe` is taken at every build (sim/git_describe.cmake), not once
# at configure time.
set(GRANULAR_GENERATED ${CMAKE_BINARY_DIR}/generated)
add_custom_target(granular_git_describe
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
          -DOUTPUT=${GRANULAR_GENERATED}/granular_git_describe.hpp
          -P ${CMAKE_SOURCE_DIR}/sim/git_describe.cmake
  BYPRODUCTS ${GRANULAR_GENERATED}/granular_git_describe.hpp
  COMMENT "git describe")

add_library(granular_warnings INTERFACE)
target_compile_options(granular_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)

add_library(granular
  sim/src/config.cpp
  sim/src/barostat.cpp
  sim/src/contact_solver.cpp
  sim/src/convergence_monitor.cpp
  sim/src/row_blocks.cpp
  sim/src/finite_output.cpp
  sim/src/neighbor_search.cpp
  sim/src/observables.cpp
  sim/src/preparation.cpp
  sim/src/run_driver.cpp
  sim/src/run_output.cpp
  sim/src/simulation.cpp
  sim/src/sweep_schedule.cpp
  sim/src/thread_policy.cpp
  sim/src/trajectory_writer.cpp
  sim/src/verlet_list.cpp
  sim/src/vtk_files.cpp)
target_include_directories(granular PUBLIC sim/include PRIVATE ${GRANULAR_GENERATED})
add_dependencies(granular granular_git_describe)
target_link_libraries(granular
  PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE nlohmann_json::nlohmann_json PkgConfig::TOMLPLUSPLUS granular_warnings)
target_compile_definitions(granular PRIVATE
  GRANULAR_VERSION="${GRANULAR_VERSION}"
  GRANULAR_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
# The sweep is the hot loop; -O3 without fast-math keeps results IEEE-exact.
# No -ffast-math. FMA contraction is allowed: with GRANULAR_NATIVE on a CPU
# with FMA it makes the sweep ~20 % faster (docs/notebook/2026-12-14.md,
# "Simulator 0.3 against 0.2"), and the last bits
# of a native and a portable build then differ; each build is deterministic.
target_compile_options(granular PRIVATE $<$<CONFIG:Release>:-O3> -ffp-contract=fast)
if(GRANULAR_NATIVE)
  target_compile_options(granular PRIVATE -march=native)
endif()

add_executable(granular-shear sim/app/main.cpp)
target_link_libraries(granular-shear PRIVATE granular CLI11::CLI11 granular_warnings)

add_executable(granular-bench bench/solver_benchmark.cpp)
target_link_libraries(granular-bench PRIVATE granular granular_warnings)
add_executable(granular-convergence bench/convergence_study.cpp)
target_link_libraries(granular-convergence PRIVATE granular granular_warnings)
add_executable(granular-stall-trace bench/stall_trace.cpp)
target_link_libraries(granular-stall-trace PRIVATE granular granular_warnings)
add_executable(granular-factorisation-cost bench/factorisation_cost.cpp)
target_link_libraries(granular-factorisation-cost PRIVATE granular granular_warnings)

option(GRANULAR_TESTS "Build the GoogleTest suite" ON)
if(GRANULAR_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_executable(granular-tests
    tests/cpp/test_contact_law.cpp
    tests/cpp/test_contact_residual.cpp
    tests/cpp/test_two_sphere_contacts.cpp
    tests/cpp/test_periodic_images.cpp
    tests/cpp/test_conservation.cpp
    tests/cpp/test_barostat.cpp
    tests/cpp/test_barostat_response.cpp
    tests/cpp/test_friction_by_position.cpp
    tests/cpp/test_layer_profile.cpp
    tests/cpp/test_overlap_correction.cpp
    tests/cpp/test_stress_tensor.cpp
    tests/cpp/test_config.cpp
    tests/cpp/test_finite_output.cpp
    tests/cpp/test_finite_state.cpp
    tests/cpp/test_observables.cpp
    tests/cpp/test_sheared_packing.cpp
    tests/cpp/test_solver_engine.cpp
    tests/cpp/test_spin_barrier.cpp
    tests/cpp/test_whole_run_threads.cpp)
  target_link_libraries(granular-tests PRIVATE granular GTest::gtest GTest::gtest_main granular_warnings)
  # Passive waiting: ctest runs tests side by side, and spinning OpenMP
  # threads on an oversubscribed machine make barriers take milliseconds.
  # A test that skips (e.g. the vector-kernel tests of a portable build) is
  # listed by ctest as "Skipped", not counted as passed.
  gtest_discover_tests(granular-tests DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 600 ENVIRONMENT OMP_WAIT_POLICY=PASSIVE
                                  SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
  if(GRANULAR_NATIVE)
    target_compile_definitions(granular-tests PRIVATE GRANULAR_NATIVE_BUILD=1)
  endif()
  add_test(NAME cli_end_to_end
           COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cpp/cli_test.sh $<TARGET_FILE:granular-shear>)
  set_tests_properties(cli_end_to_end PROPERTIES TIMEOUT 300)
endif()
