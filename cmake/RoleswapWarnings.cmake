# roleswap_warnings(target): the project's warning set, applied to every target we compile.
function(roleswap_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
  if(ROLESWAP_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
