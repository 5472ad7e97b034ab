# coevo_link_closure(TARGET OUT_VAR): every library TARGET links, directly or through others (its
# link closure), as names: CMake targets (aliases resolved) and plain library names or paths, each
# once, sorted. Generator expressions that only qualify a library ($<LINK_ONLY:x>) count as it;
# other ones are kept as written.
function(coevo_link_closure target out_var)
  set(seen)
  set(queue ${target})
  while(queue)
    list(POP_FRONT queue item)
    string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" item "${item}")
    if(TARGET ${item})
      get_target_property(_aliased ${item} ALIASED_TARGET)
      if(_aliased)
        set(item ${_aliased})
      endif()
    endif()
    if(item IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${item})
    if(NOT TARGET ${item})
      continue()
    endif()
    get_target_property(_type ${item} TYPE)
    set(_deps)
    get_target_property(_interface ${item} INTERFACE_LINK_LIBRARIES)
    if(_interface)
      list(APPEND _deps ${_interface})
    endif()
    if(NOT _type STREQUAL "INTERFACE_LIBRARY")
      get_target_property(_own ${item} LINK_LIBRARIES)
      if(_own)
        list(APPEND _deps ${_own})
      endif()
    endif()
    list(APPEND queue ${_deps})
  endwhile()
  list(REMOVE_ITEM seen ${target})
  list(SORT seen)
  set(${out_var} ${seen} PARENT_SCOPE)
endfunction()

# coevo_link_closure_test(NAME TARGET FORBIDDEN_REGEX [WILL_FAIL]): the test NAME fails when a
# library of TARGET's link closure matches FORBIDDEN_REGEX (case-insensitive), naming it. The
# closure is written at configure time into link_closure/TARGET.txt of the calling directory's
# build folder, from the build's own link graph. WILL_FAIL: the test passes only if it finds one
# of the physics back ends and says so (a check that the checker still sees them).
function(coevo_link_closure_test name target forbidden)
  cmake_parse_arguments(ARG "WILL_FAIL" "" "" ${ARGN})
  coevo_link_closure(${target} _closure)
  set(_file ${CMAKE_CURRENT_BINARY_DIR}/link_closure/${target}.txt)
  list(JOIN _closure "\n" _text)
  file(WRITE ${_file} "${_text}\n")
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DCLOSURE=${_file} -DTARGET=${target} "-DFORBIDDEN=${forbidden}"
                                -P ${PROJECT_SOURCE_DIR}/cmake/CoevoCheckLinkClosure.cmake)
  if(ARG_WILL_FAIL)
    # Passes on the checker's own finding only (a forbidden library named), not on any failure of
    # the script such as an unreadable closure file.
    set_tests_properties(${name} PROPERTIES PASS_REGULAR_EXPRESSION "${target} links[\n ]+[^\n]*(mujoco|bullet)")
  endif()
endfunction()
