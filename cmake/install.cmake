# Installs the `foliated` C/C++ package into a prefix (script mode):
#
#   cargo build --release --lib
#   cmake -DPREFIX=/some/prefix -P cmake/install.cmake
#
# writes
#   PREFIX/include/foliated.h, PREFIX/include/foliated/*.h and *.hpp   the C ABI and the C++ headers
#   PREFIX/lib/libfoliated.so, PREFIX/lib/libfoliated.a                from target/release
#   PREFIX/lib/cmake/Foliated/FoliatedConfig{,Version}.cmake            for find_package(Foliated)
#
# after which a project finds the package with CMAKE_PREFIX_PATH=PREFIX. A relative PREFIX is taken relative
# to the current directory. Files already in PREFIX are overwritten; nothing else there is touched.

cmake_minimum_required(VERSION 3.16)

if(NOT DEFINED PREFIX OR PREFIX STREQUAL "")
    message(FATAL_ERROR "install.cmake: name the destination, as in cmake -DPREFIX=<prefix> -P install.cmake")
endif()
get_filename_component(_prefix "${PREFIX}" ABSOLUTE)
get_filename_component(_root "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)
set(_lib_dir "${_root}/target/release")

set(_libraries "${_lib_dir}/libfoliated.so" "${_lib_dir}/libfoliated.a")
foreach(_lib IN LISTS _libraries)
    if(NOT EXISTS "${_lib}")
        message(FATAL_ERROR
                "install.cmake: ${_lib} is missing: run `cargo build --release --lib` in ${_root} first")
    endif()
endforeach()
if(NOT EXISTS "${_root}/include/foliated/GuidedStateSampler.h")
    message(FATAL_ERROR
            "install.cmake: ${_root}/include/foliated/ has no headers: is ${_root} the foliated repository?")
endif()

file(GLOB _c_headers "${_root}/include/*.h")
file(GLOB _cxx_headers "${_root}/include/foliated/*.h" "${_root}/include/foliated/*.hpp")

file(INSTALL ${_c_headers} DESTINATION "${_prefix}/include")
file(INSTALL ${_cxx_headers} DESTINATION "${_prefix}/include/foliated")
# The shared library as cargo wrote it (build.rs exports the C ABI only); the static one localized so that it
# exports the C ABI only too (FoliatedStatic.cmake).
file(INSTALL "${_lib_dir}/libfoliated.so" DESTINATION "${_prefix}/lib")
include("${CMAKE_CURRENT_LIST_DIR}/FoliatedStatic.cmake")
_foliated_localize_archive("${_lib_dir}/libfoliated.a" "${_prefix}/lib/libfoliated.a")
file(INSTALL "${_root}/cmake/FoliatedConfig.cmake" "${_root}/cmake/FoliatedConfigVersion.cmake"
     DESTINATION "${_prefix}/lib/cmake/Foliated")
message(STATUS "Installed foliated into ${_prefix}: find_package(Foliated) with CMAKE_PREFIX_PATH=${_prefix}")
