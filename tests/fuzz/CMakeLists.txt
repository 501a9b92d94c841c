# libFuzzer target; configure with clang and -DCOMICPASS_FUZZ=ON
# (tests/fuzz/run.sh does this).
add_executable(comicpass_fuzz fuzz_gbuffer.cpp)
target_link_libraries(comicpass_fuzz PRIVATE comicpass::comicpass)
target_compile_options(comicpass_fuzz PRIVATE -fsanitize=fuzzer)
target_link_options(comicpass_fuzz PRIVATE -fsanitize=fuzzer)
