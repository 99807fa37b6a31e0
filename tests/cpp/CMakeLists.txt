# The C/C++ clients of `foliated`, built as an outside project would build them: find_package(Foliated)
# and link Foliated::foliated. tests/cpp_client.rs configures, builds and runs this project.
#
#   cargo build --release --lib
#   cmake -S tests/cpp -B build/cpp -DFoliated_DIR=$PWD/cmake    # or CMAKE_PREFIX_PATH=<install prefix>
#   cmake --build build/cpp && ctest --test-dir build/cpp --output-on-failure
#
# Options: FOLIATED_SANITIZE=ON builds with AddressSanitizer (and LeakSanitizer); FOLIATED_USE_STATIC=ON
# (read by FoliatedConfig.cmake) links libfoliated.a instead of libfoliated.so.

cmake_minimum_required(VERSION 3.16)
project(foliated_cpp_examples C CXX)
enable_testing()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# AddressSanitizer, with LeakSanitizer when run under ASAN_OPTIONS=detect_leaks=1. atlas_guided runs clean
# under both (OMPL 1.5.2 and boost included), so no suppressions file is used. capi_misuse (C) also gets
# UndefinedBehaviorSanitizer, every finding fatal.
option(FOLIATED_SANITIZE "Build the examples with AddressSanitizer (-fsanitize=address)" OFF)
if(FOLIATED_SANITIZE)
    add_compile_options(-fsanitize=address -fno-omit-frame-pointer)
    add_link_options(-fsanitize=address -fno-omit-frame-pointer)
endif()

find_package(Foliated 0.1 REQUIRED)

# The examples, one executable per source file <name>.cpp, each linking Foliated::foliated:
#   atlas_guided     a stock OMPL planner sampling through foliated::GuidedStateSampler (C++ headers only)
#   foliated_repmap  FoliatedRepMap on its own problem through include/foliated.h and FoliatedPlanner.h
#   gmm_roundtrip    fit a GMM with options, read it, save and reload it (foliated.h and foliated.hpp)
#   guided_sampling  GuidedStateSampler's sampleUniformNear/sampleGaussian steer towards the guidance;
#                    GuidedValidStateSampler over it
#   ompl_planner     FoliatedRepMap as an ompl::base::Planner: SimpleSetup, Benchmark, termination, misuse, leaks
#   static_projection  a projection in libompl from an application that links the library (static: no
#                    exported Eigen instantiations of ours may replace libompl's)
set(FOLIATED_EXAMPLES
    atlas_guided
    foliated_repmap
    gmm_roundtrip
    guided_sampling
    ompl_planner
    static_projection
)

# The examples' problem (examples/two_spheres.h) is the clients' two-sphere problem too (spheres.h).
set(FOLIATED_EXAMPLES_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../../examples")
foreach(example IN LISTS FOLIATED_EXAMPLES)
    add_executable(${example} ${example}.cpp)
    target_link_libraries(${example} PRIVATE Foliated::foliated)
    target_include_directories(${example} PRIVATE "${FOLIATED_EXAMPLES_DIR}")
    if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
        target_compile_options(${example} PRIVATE -Wall -Wextra)
    endif()
    if(NOT example STREQUAL "ompl_planner")
        add_test(NAME ${example} COMMAND ${example})
    endif()
endforeach()

# capi_misuse: every foliated_* function of include/foliated.h called from C with NULLs, zero and huge sizes,
# wrapped size products, out-of-range indices and non-finite values; each must return a status.
set(CMAKE_C_STANDARD 11)
add_executable(capi_misuse capi_misuse.c)
# Linked as C++: the static library needs the C++ runtime (FOLIATED_USE_STATIC=ON).
set_target_properties(capi_misuse PROPERTIES LINKER_LANGUAGE CXX)
target_link_libraries(capi_misuse PRIVATE Foliated::foliated m)
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(capi_misuse PRIVATE -Wall -Wextra)
endif()
if(FOLIATED_SANITIZE)
    target_compile_options(capi_misuse PRIVATE -fsanitize=undefined -fno-sanitize-recover=undefined)
    target_link_options(capi_misuse PRIVATE -fsanitize=undefined)
endif()
add_test(NAME capi_misuse COMMAND capi_misuse)
set_tests_properties(capi_misuse PROPERTIES WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# ompl_planner writes the log of its ompl::tools::Benchmark (tests/cpp_client.rs loads it into a database).
if(TARGET ompl_planner)
    add_test(NAME ompl_planner COMMAND ompl_planner ${CMAKE_CURRENT_BINARY_DIR}/ompl_planner.log)
endif()

# The same example again, writing an OMPL benchmark log that ompl_benchmark_statistics reads.
if(TARGET atlas_guided)
    add_test(NAME atlas_guided_benchmark COMMAND atlas_guided ${CMAKE_CURRENT_BINARY_DIR}/atlas_guided.log)
endif()

# The user-facing examples of examples/ (their own CMakeLists.txt), built and run with the clients.
add_subdirectory("${FOLIATED_EXAMPLES_DIR}" examples)
