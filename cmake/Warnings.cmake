# comicpass_warnings(TARGET [TESTS]): the project's warning flags on a target
# of its own; errors with COMICPASS_WERROR (CI builds so). TESTS: a test
# target, where GoogleTest's EXPECT macros inside if/else and test tables
# that leave fields at their defaults are the idiom, not a slip.
function(comicpass_warnings target)
  cmake_parse_arguments(ARG "TESTS" "" "" ${ARGN})
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  if(ARG_TESTS)
    target_compile_options(${target} PRIVATE -Wno-dangling-else
                           -Wno-missing-field-initializers)
  endif()
  if(COMICPASS_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
