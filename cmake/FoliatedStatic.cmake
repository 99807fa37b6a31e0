# FoliatedStatic.cmake: makes the static library of `foliated` export the C ABI and nothing else (BSD-3-Clause).
#
#   _foliated_localize_archive(<in> <out>)
#
# reads <in>, the libfoliated.a that cargo writes (rustc's staticlib: this crate's objects, the C++ shim's, and
# those of every Rust dependency and of Rust's std), and writes <out>, an archive of one object in which every
# symbol but the C ABI (foliated_*) is local:
#   1. `ld -r --whole-archive --force-group-allocation`: every member partially linked into one relocatable
#      object, its section groups (COMDAT) dissolved. A COMDAT group of ours (an Eigen or OMPL template
#      instantiated by the shim) would otherwise still be folded with the application's group of the same
#      name, and the application could end up calling our copy, built with other flags (issue 13: libompl's
#      Constraint::project aborted in JacobiSVD), or ours referring to a discarded copy;
#   2. `objcopy --keep-global-symbols=<the foliated_* functions it defines, read with readelf>`: every other
#      defined symbol made
#      local (the Rust and C++ internals, the cxx bridge's helpers, std); undefined ones (glibc, libstdc++,
#      OMPL, FCL, ...) stay as they are, resolved by the application's link as before;
#      STB_GNU_UNIQUE objects, which objcopy cannot make local, renamed (_foliated_local_<name>);
#   3. `ar`: the object archived alone.
# An application that links <out> can bind only to foliated_* symbols of it, whatever its link options.
# GNU binutils (ld.bfd >= 2.29 for --force-group-allocation, objcopy, readelf, ar) on ELF platforms.
#
# Used by FoliatedConfig.cmake for the source-tree layout (the archive of target/release, localized into the
# build directory at configure time) and by install.cmake (the installed archive is the localized one).
# Script mode also works: cmake -DIN=<in> -DOUT=<out> -P FoliatedStatic.cmake

function(_foliated_localize_archive in out)
    foreach(_tool IN ITEMS ld objcopy readelf ar)
        string(TOUPPER "${_tool}" _upper)
        find_program(Foliated_${_upper}_PROGRAM NAMES "${_tool}.bfd" "${_tool}" gcc-${_tool})
        if(NOT Foliated_${_upper}_PROGRAM)
            message(FATAL_ERROR "Foliated: `${_tool}` (GNU binutils) not found: it makes libfoliated.a export "
                                "only the C ABI (install the Debian package binutils)")
        endif()
    endforeach()
    get_filename_component(_dir "${out}" DIRECTORY)
    set(_work "${out}.work")
    file(REMOVE_RECURSE "${_work}")
    file(MAKE_DIRECTORY "${_work}" "${_dir}")
    set(_object "${_work}/foliated.o")
    execute_process(
        COMMAND "${Foliated_LD_PROGRAM}" -r --force-group-allocation --whole-archive "${in}" --no-whole-archive
                -o "${_object}"
        RESULT_VARIABLE _rc ERROR_VARIABLE _err)
    if(NOT _rc EQUAL 0)
        message(FATAL_ERROR "Foliated: `ld -r` of ${in} failed (${_rc}): ${_err}")
    endif()
    # readelf, not nm: the Rust objects carry embedded LLVM bitcode (.llvmbc), which nm hands to the LLVM
    # plugin of bfd-plugins/ when one is installed, and that aborts on it.
    execute_process(COMMAND "${Foliated_READELF_PROGRAM}" --syms --wide "${_object}" RESULT_VARIABLE _rc
                    OUTPUT_VARIABLE _symbols ERROR_VARIABLE _err)
    if(NOT _rc EQUAL 0)
        message(FATAL_ERROR "Foliated: `readelf --syms` of ${_object} failed (${_rc}): ${_err}")
    endif()
    # "Num: Value Size Type Bind Vis Ndx Name": the defined GLOBAL foliated_* symbols are the C ABI.
    string(REGEX MATCHALL "[0-9]+: [0-9a-f]+ +[0-9]+ FUNC +GLOBAL +DEFAULT +[0-9]+ foliated_[A-Za-z0-9_]+" _abi
                 "${_symbols}")
    set(_keep "")
    foreach(_line IN LISTS _abi)
        string(REGEX REPLACE ".* (foliated_[A-Za-z0-9_]+)$" "\\1" _name "${_line}")
        string(APPEND _keep "${_name}\n")
    endforeach()
    if(_keep STREQUAL "")
        message(FATAL_ERROR "Foliated: ${in} defines no foliated_* symbol: is it libfoliated.a?")
    endif()
    file(WRITE "${_work}/c-abi.txt" "${_keep}")
    # STB_GNU_UNIQUE objects (function-local statics of inline functions: libstdc++'s _Sp_make_shared_tag, the
    # digits of to_chars, Eigen's cache sizes) cannot be made local, and with their COMDAT groups dissolved they
    # would clash with the application's own ("multiple definition"): they are renamed, ours alone.
    string(REGEX MATCHALL "[0-9]+: [0-9a-f]+ +[0-9]+ [A-Z_]+ +UNIQUE +[A-Z]+ +[0-9]+ [^ \n]+" _unique "${_symbols}")
    set(_rename "")
    foreach(_line IN LISTS _unique)
        string(REGEX REPLACE ".* ([^ ]+)$" "\\1" _name "${_line}")
        string(APPEND _rename "${_name} _foliated_local_${_name}\n")
    endforeach()
    file(WRITE "${_work}/unique.txt" "${_rename}")
    # Also without the embedded bitcode and LLVM's address-significance table, which no linker of the
    # application needs and which only LLVM tools read.
    execute_process(COMMAND "${Foliated_OBJCOPY_PROGRAM}" "--keep-global-symbols=${_work}/c-abi.txt"
                            "--redefine-syms=${_work}/unique.txt"
                            --remove-section=.llvmbc --remove-section=.llvmcmd --remove-section=.llvm_addrsig
                            "${_object}"
                    RESULT_VARIABLE _rc ERROR_VARIABLE _err)
    if(NOT _rc EQUAL 0)
        message(FATAL_ERROR "Foliated: `objcopy --keep-global-symbols` on ${_object} failed (${_rc}): ${_err}")
    endif()
    file(REMOVE "${out}.tmp")
    execute_process(COMMAND "${Foliated_AR_PROGRAM}" qcs "${out}.tmp" "${_object}" RESULT_VARIABLE _rc
                    ERROR_VARIABLE _err)
    if(NOT _rc EQUAL 0)
        message(FATAL_ERROR "Foliated: `ar` of ${out} failed (${_rc}): ${_err}")
    endif()
    file(RENAME "${out}.tmp" "${out}")
    file(REMOVE_RECURSE "${_work}")
endfunction()

if(CMAKE_SCRIPT_MODE_FILE STREQUAL CMAKE_CURRENT_LIST_FILE)
    if(NOT DEFINED IN OR NOT DEFINED OUT)
        message(FATAL_ERROR "usage: cmake -DIN=<libfoliated.a> -DOUT=<localized.a> -P FoliatedStatic.cmake")
    endif()
    _foliated_localize_archive("${IN}" "${OUT}")
endif()
