# Google Benchmark: the passes alone, on an in-memory 1080p G-buffer.
add_executable(comicpass_bench bench_passes.cpp)
target_link_libraries(comicpass_bench PRIVATE comicpass_testkit
                      benchmark::benchmark)

add_executable(comicpass_score_lines score_lines.cpp)
target_link_libraries(comicpass_score_lines PRIVATE comicpass_testkit)

add_executable(comicpass_colour_change colour_change.cpp)
target_link_libraries(comicpass_colour_change PRIVATE comicpass_testkit)

# The decode floor of an EXR: its chunks inflated by libdeflate alone.
add_executable(comicpass_decode_floor decode_floor.cpp)
target_link_libraries(comicpass_decode_floor PRIVATE OpenEXR::OpenEXRCore
                      PkgConfig::LIBDEFLATE Threads::Threads)

# What memory costs when first written: 4 KB pages, huge pages, populated.
add_executable(comicpass_first_touch first_touch.cpp)
