# The examples of `foliated`: OMPL applications planning a foliated problem of their own (two_spheres.h) with
# foliated::FoliatedRepMap, the way a user writes one.
#
#   constrained_planning  SimpleSetup with a FoliatedRepMap variant, MTG or ALEF (--planner) on a Projected or
#                         Atlas state space (--space), in the style of OMPL's demos/constraint/; the solution
#                         is printed and checked
#   planner_benchmark     ompl::tools::Benchmark of the six task planners on the same problem, writing a log
#                         that ompl_benchmark_statistics loads into a database
#
# On their own (a project of their own, as a copy of this folder would be):
#   cargo build --release --lib
#   cmake -S examples -B build/examples -DFoliated_DIR=$PWD/cmake    # or CMAKE_PREFIX_PATH=<install prefix>
#   cmake --build build/examples && ctest --test-dir build/examples --output-on-failure
# tests/cpp/CMakeLists.txt adds this folder, so that the suite (tests/cpp_client.rs) builds and runs them.

cmake_minimum_required(VERSION 3.16)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
    # On their own; inside tests/cpp, its project has found the package.
    project(foliated_examples CXX)
    enable_testing()
    find_package(Foliated 0.1 REQUIRED)
endif()

foreach(example IN ITEMS constrained_planning planner_benchmark)
    add_executable(example_${example} ${example}.cpp)
    target_compile_features(example_${example} PRIVATE cxx_std_17)
    target_link_libraries(example_${example} PRIVATE Foliated::foliated)
    if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
        target_compile_options(example_${example} PRIVATE -Wall -Wextra)
    endif()
endforeach()

# Each planner family once, on the space its variant chooses and on the other one.
add_test(NAME example_constrained_repmap COMMAND example_constrained_planning --planner repmap)
add_test(NAME example_constrained_repmap_atlas_dynamic
         COMMAND example_constrained_planning --planner repmap-atlas-dynamic --space variant)
add_test(NAME example_constrained_repmap_dynamic_atlas
         COMMAND example_constrained_planning --planner repmap-dynamic --space atlas)
add_test(NAME example_constrained_mtg_atlas COMMAND example_constrained_planning -p mtg -s AT)
add_test(NAME example_constrained_alef
         COMMAND example_constrained_planning --planner alef --space projected
                 --output ${CMAKE_CURRENT_BINARY_DIR}/alef_path.txt)
# A bad option exits 2.
add_test(NAME example_constrained_bad_space COMMAND example_constrained_planning --space tangent-bundle)
set_tests_properties(example_constrained_bad_space PROPERTIES WILL_FAIL TRUE)
add_test(NAME example_planner_benchmark
         COMMAND example_planner_benchmark --runs 10 --time 5
                 --output ${CMAKE_CURRENT_BINARY_DIR}/foliated_benchmark.log)
