# COMICPASS_SANITIZE: a list of sanitizers for every target of the build,
# e.g. -DCOMICPASS_SANITIZE=address,undefined (clang or gcc). A report is
# fatal: UBSan does not recover.
set(COMICPASS_SANITIZE "" CACHE STRING
    "Sanitizers to build with, comma-separated (address, undefined, thread)")
if(COMICPASS_SANITIZE)
  set(flags -fsanitize=${COMICPASS_SANITIZE} -fno-omit-frame-pointer)
  if(COMICPASS_SANITIZE MATCHES "undefined")
    list(APPEND flags -fno-sanitize-recover=undefined)
  endif()
  add_compile_options(${flags})
  add_link_options(-fsanitize=${COMICPASS_SANITIZE})
endif()
