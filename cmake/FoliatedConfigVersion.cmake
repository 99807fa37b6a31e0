# FoliatedConfigVersion.cmake: the version of the `foliated` CMake package, read by find_package(Foliated).
#
# PACKAGE_VERSION must equal `version` in Cargo.toml (tests/cpp_client.rs checks it). Compatibility follows
# Cargo's semantic versioning, which is SameMajorVersion except below 1.0, where the minor version is the
# breaking one: a request for X.Y[.Z] is met by this version V when V >= X.Y.Z and V has the same major
# version (and, while the major version is 0, the same minor version). EXACT requests need V == X.Y.Z.

set(PACKAGE_VERSION "0.1.0")

set(PACKAGE_VERSION_COMPATIBLE FALSE)
set(PACKAGE_VERSION_EXACT FALSE)
if(NOT PACKAGE_FIND_VERSION)
    # find_package(Foliated) without a version: any version will do.
    set(PACKAGE_VERSION_COMPATIBLE TRUE)
elseif(PACKAGE_FIND_VERSION VERSION_LESS_EQUAL PACKAGE_VERSION)
    string(REGEX MATCH "^([0-9]+)\\.([0-9]+)" _foliated_have "${PACKAGE_VERSION}")
    set(_foliated_have_major "${CMAKE_MATCH_1}")
    set(_foliated_have_minor "${CMAKE_MATCH_2}")
    if(PACKAGE_FIND_VERSION_MAJOR EQUAL _foliated_have_major AND
       (_foliated_have_major GREATER 0 OR PACKAGE_FIND_VERSION_MINOR EQUAL _foliated_have_minor))
        set(PACKAGE_VERSION_COMPATIBLE TRUE)
    endif()
endif()
if(PACKAGE_FIND_VERSION AND PACKAGE_FIND_VERSION VERSION_EQUAL PACKAGE_VERSION)
    set(PACKAGE_VERSION_EXACT TRUE)
endif()

# The libraries are 64-bit (cargo's host target): reject a 32-bit consumer, as CMake's generated files do.
if(CMAKE_SIZEOF_VOID_P AND NOT CMAKE_SIZEOF_VOID_P EQUAL 8)
    set(PACKAGE_VERSION "${PACKAGE_VERSION} (64bit)")
    set(PACKAGE_VERSION_COMPATIBLE FALSE)
    set(PACKAGE_VERSION_UNSUITABLE TRUE)
endif()
