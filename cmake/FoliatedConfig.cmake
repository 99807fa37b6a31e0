# FoliatedConfig.cmake: the CMake package of `foliated` (BSD-3-Clause), found by find_package(Foliated).
#
# Usage:
#   find_package(Foliated 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE Foliated::foliated)
#
# Imported targets:
#   Foliated::foliated         the library behind include/foliated.h and include/foliated/*.h: the shared
#                              one (libfoliated.so) by default, the static one when FOLIATED_USE_STATIC is ON
#   Foliated::foliated_shared  libfoliated.so, when present
#   Foliated::foliated_static  libfoliated.a, when present (in the source tree: when FOLIATED_USE_STATIC is ON),
#                              with every native library it needs
#
# Both carry the include directories of our headers and of the headers they include (OMPL 1.5, Eigen 3,
# Boost) and link OMPL, which the C++ headers (GuidedStateSampler.h, FoliatedPlanner.h) use.
#
# Variables set: Foliated_FOUND, Foliated_VERSION, Foliated_INCLUDE_DIRS, Foliated_SHARED_LIBRARY,
# Foliated_STATIC_LIBRARY (the archive the static target links: in the source tree, a copy of
# target/release/libfoliated.a localized to the C ABI in <build>/foliated-static/, see FoliatedStatic.cmake).
#
# Two layouts are recognised, relative to this file's own directory (no absolute path is written here):
#   source tree  <repo>/cmake/FoliatedConfig.cmake: headers in <repo>/include, libraries in
#                <repo>/target/release (built by `cargo build --release --lib`); use
#                -DFoliated_DIR=<repo>/cmake or CMAKE_PREFIX_PATH=<repo>/cmake
#   installed    <prefix>/lib/cmake/Foliated/FoliatedConfig.cmake: headers in <prefix>/include, libraries in
#                <prefix>/lib (written by `cmake -DPREFIX=<prefix> -P <repo>/cmake/install.cmake`)
#
# The native dependencies are located by name (find_library / find_path), not through OMPL's pkg-config or
# CMake files, which Debian 12 ships broken (an absolute boost path and a `_link_dirs-NOTFOUND` entry).

if(CMAKE_VERSION VERSION_LESS 3.16)
    message(FATAL_ERROR "Foliated: CMake 3.16 or newer is required (this is ${CMAKE_VERSION})")
endif()

if(TARGET Foliated::foliated)
    set(Foliated_FOUND TRUE)
    return()
endif()

option(FOLIATED_USE_STATIC "Make Foliated::foliated the static library (libfoliated.a)" OFF)

# Fails the find_package() call with a message (its arguments, concatenated) naming what is missing and how
# to get it. find_package() shows it: as an error (fatal at the end of configuration) under REQUIRED, as a
# warning otherwise, not at all under QUIET. A macro, so that return() leaves this file.
macro(_foliated_fail)
    string(CONCAT Foliated_NOT_FOUND_MESSAGE ${ARGV})
    set(Foliated_FOUND FALSE)
    return()
endmacro()

# ---- our headers and libraries ------------------------------------------------------------------------
get_filename_component(_foliated_here "${CMAKE_CURRENT_LIST_DIR}" REALPATH)
set(_foliated_source_tree FALSE)
if(EXISTS "${_foliated_here}/../Cargo.toml" AND EXISTS "${_foliated_here}/../include/foliated")
    set(_foliated_source_tree TRUE)
    get_filename_component(_foliated_root "${_foliated_here}/.." ABSOLUTE)
    set(_foliated_include_dir "${_foliated_root}/include")
    set(_foliated_lib_dir "${_foliated_root}/target/release")
    set(_foliated_build_hint "run `cargo build --release --lib` in ${_foliated_root}")
else()
    get_filename_component(_foliated_prefix "${_foliated_here}/../../.." ABSOLUTE)
    set(_foliated_include_dir "${_foliated_prefix}/include")
    set(_foliated_lib_dir "${_foliated_prefix}/lib")
    set(_foliated_build_hint
        "run `cargo build --release --lib` in the foliated repository, then "
        "`cmake -DPREFIX=${_foliated_prefix} -P <repo>/cmake/install.cmake`")
endif()
string(CONCAT _foliated_build_hint ${_foliated_build_hint})

if(NOT EXISTS "${_foliated_include_dir}/foliated/GuidedStateSampler.h")
    _foliated_fail("headers not found: ${_foliated_include_dir}/foliated/GuidedStateSampler.h is missing "
                   "(${_foliated_build_hint})")
endif()

# Our own libraries sit at one known place of the layout, so they are tested there rather than searched for
# (a cached find_library result would outlive a change of Foliated_DIR).
set(Foliated_SHARED_LIBRARY "${_foliated_lib_dir}/libfoliated.so")
set(Foliated_STATIC_LIBRARY "${_foliated_lib_dir}/libfoliated.a")
foreach(_foliated_lib IN ITEMS Foliated_SHARED_LIBRARY Foliated_STATIC_LIBRARY)
    if(NOT EXISTS "${${_foliated_lib}}")
        set(${_foliated_lib} "${_foliated_lib}-NOTFOUND")
    endif()
endforeach()
# The static library exports the C ABI only (FoliatedStatic.cmake): install.cmake installs it so; in the source
# tree, the archive cargo wrote is localized into this build's directory now, and again at the next configure
# after cargo rewrote it (the build re-runs the configuration when it changes).
if(Foliated_STATIC_LIBRARY AND _foliated_source_tree AND NOT FOLIATED_USE_STATIC)
    # Localizing takes a few seconds (a partial link of the whole archive): only for a build that links it.
    set(Foliated_STATIC_LIBRARY "Foliated_STATIC_LIBRARY-NOTFOUND")
elseif(Foliated_STATIC_LIBRARY AND _foliated_source_tree)
    set(_foliated_raw_archive "${Foliated_STATIC_LIBRARY}")
    set(Foliated_STATIC_LIBRARY "${CMAKE_BINARY_DIR}/foliated-static/libfoliated.a")
    if(NOT EXISTS "${Foliated_STATIC_LIBRARY}" OR "${_foliated_raw_archive}" IS_NEWER_THAN
                                                   "${Foliated_STATIC_LIBRARY}")
        include("${_foliated_here}/FoliatedStatic.cmake")
        _foliated_localize_archive("${_foliated_raw_archive}" "${Foliated_STATIC_LIBRARY}")
    endif()
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_foliated_raw_archive}")
endif()

if(FOLIATED_USE_STATIC AND NOT Foliated_STATIC_LIBRARY)
    _foliated_fail("FOLIATED_USE_STATIC is ON but ${_foliated_lib_dir}/libfoliated.a is missing "
                   "(${_foliated_build_hint})")
elseif(NOT FOLIATED_USE_STATIC AND NOT Foliated_SHARED_LIBRARY)
    _foliated_fail("${_foliated_lib_dir}/libfoliated.so is missing (${_foliated_build_hint}, "
                   "or set FOLIATED_USE_STATIC=ON to use libfoliated.a)")
endif()

# ---- what our headers include and what the libraries link -----------------------------------------------
# _foliated_find_header(<var> <file> <Debian package> [find_path options...]) and
# _foliated_find_library(<var> <name> <Debian package>): find_path / find_library (cached, so a user can set
# <var> to override), failing with a message that names the package.
macro(_foliated_find_header var file package)
    find_path(${var} NAMES "${file}" ${ARGN})
    if(NOT ${var})
        _foliated_fail("header <${file}> not found (install the Debian package ${package}, or add its "
                       "prefix to CMAKE_PREFIX_PATH)")
    endif()
endmacro()

macro(_foliated_find_library var name package)
    find_library(${var} NAMES "${name}")
    if(NOT ${var})
        _foliated_fail("library lib${name} not found (install the Debian package ${package}, or add its "
                       "prefix to CMAKE_PREFIX_PATH)")
    endif()
endmacro()

_foliated_find_header(Foliated_OMPL_INCLUDE_DIR ompl/base/Constraint.h libompl-dev
                      PATH_SUFFIXES ompl-1.5 ompl-1.6 ompl)
_foliated_find_header(Foliated_EIGEN3_INCLUDE_DIR Eigen/Core libeigen3-dev PATH_SUFFIXES eigen3)
_foliated_find_header(Foliated_BOOST_INCLUDE_DIR boost/version.hpp libboost-dev)

_foliated_find_library(Foliated_OMPL_LIBRARY ompl libompl-dev)

set(Foliated_INCLUDE_DIRS
    "${_foliated_include_dir}" "${Foliated_OMPL_INCLUDE_DIR}" "${Foliated_EIGEN3_INCLUDE_DIR}"
    "${Foliated_BOOST_INCLUDE_DIR}")
list(REMOVE_DUPLICATES Foliated_INCLUDE_DIRS)

if(Foliated_STATIC_LIBRARY)
    # What build.rs links (cargo:rustc-link-lib), then what the C++ shim and Rust's std need (libstdc++,
    # threads, dl, libm; glibc 2.34+ has rt and util in libc).
    set(_foliated_native)
    foreach(_foliated_dep IN ITEMS fcl:libfcl-dev ccd:libccd-dev urdfdom_model:liburdfdom-dev
                                   console_bridge:libconsole-bridge-dev
                                   boost_serialization:libboost-serialization-dev
                                   boost_filesystem:libboost-filesystem-dev
                                   boost_system:libboost-system-dev)
        string(REPLACE ":" ";" _foliated_pair "${_foliated_dep}")
        list(GET _foliated_pair 0 _foliated_name)
        list(GET _foliated_pair 1 _foliated_package)
        _foliated_find_library(Foliated_${_foliated_name}_LIBRARY ${_foliated_name} ${_foliated_package})
        list(APPEND _foliated_native "${Foliated_${_foliated_name}_LIBRARY}")
    endforeach()
    include(CMakeFindDependencyMacro)
    find_dependency(Threads)
    set(_foliated_static_deps "${Foliated_OMPL_LIBRARY}" ${_foliated_native} stdc++ Threads::Threads
                              ${CMAKE_DL_LIBS} m)
endif()

# ---- targets -------------------------------------------------------------------------------------------
if(Foliated_SHARED_LIBRARY)
    add_library(Foliated::foliated_shared SHARED IMPORTED)
    set_target_properties(Foliated::foliated_shared PROPERTIES
        IMPORTED_LOCATION "${Foliated_SHARED_LIBRARY}"
        # cargo gives a cdylib no DT_SONAME: linked as -L<dir> -lfoliated, an executable records
        # "libfoliated.so" (found through its RUNPATH), not the absolute path it was linked from.
        IMPORTED_NO_SONAME TRUE
        INTERFACE_INCLUDE_DIRECTORIES "${Foliated_INCLUDE_DIRS}"
        INTERFACE_LINK_LIBRARIES "${Foliated_OMPL_LIBRARY}")
endif()

if(Foliated_STATIC_LIBRARY)
    add_library(Foliated::foliated_static STATIC IMPORTED)
    set_target_properties(Foliated::foliated_static PROPERTIES
        IMPORTED_LOCATION "${Foliated_STATIC_LIBRARY}"
        INTERFACE_INCLUDE_DIRECTORIES "${Foliated_INCLUDE_DIRS}"
        INTERFACE_LINK_LIBRARIES "${_foliated_static_deps}")
    # The archive's own copies of template code (Eigen's JacobiSVD, OMPL's and boost's inline functions) must
    # stay inside the application: exported from an executable, they would replace libompl's instantiations,
    # built with other flags, and OMPL aborts in Constraint::project. The archive needs no link option for
    # that: every symbol of it but the C ABI is local (FoliatedStatic.cmake).
endif()

add_library(Foliated::foliated INTERFACE IMPORTED)
if(FOLIATED_USE_STATIC)
    set_target_properties(Foliated::foliated PROPERTIES INTERFACE_LINK_LIBRARIES Foliated::foliated_static)
else()
    set_target_properties(Foliated::foliated PROPERTIES INTERFACE_LINK_LIBRARIES Foliated::foliated_shared)
endif()

set(Foliated_FOUND TRUE)
if(NOT Foliated_FIND_QUIETLY)
    if(FOLIATED_USE_STATIC)
        message(STATUS "Found Foliated ${Foliated_VERSION}: ${Foliated_STATIC_LIBRARY}")
    else()
        message(STATUS "Found Foliated ${Foliated_VERSION}: ${Foliated_SHARED_LIBRARY}")
    endif()
endif()
