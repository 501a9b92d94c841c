# libFuzzer targets, one per stage; configure with clang and
# -DCOMICPASS_FUZZ=ON (tests/fuzz/run.sh does this).
foreach(stage header decode pipeline look manifest)
  add_executable(comicpass_fuzz_${stage} fuzz_${stage}.cpp)
  target_link_libraries(comicpass_fuzz_${stage} PRIVATE comicpass_internal)
  target_compile_options(comicpass_fuzz_${stage} PRIVATE -fsanitize=fuzzer)
  target_link_options(comicpass_fuzz_${stage} PRIVATE -fsanitize=fuzzer)
endforeach()
