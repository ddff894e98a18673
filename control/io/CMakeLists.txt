# lfsim::io: reading what a user names within stated limits (input_file.hpp) and
# crash-safe output (atomic_file.hpp, temporaries.hpp), the progress bar (progress.hpp), a pool of worker processes (process_pool.hpp), shared by vision (calibration files, images), the
# scene reader, the dataset writer and the CLI. POSIX only; no other dependency.
add_library(lfsim_io src/atomic_file.cpp src/process_pool.cpp src/progress.cpp src/temporaries.cpp)
add_library(lfsim::io ALIAS lfsim_io)
target_include_directories(lfsim_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lfsim_io PRIVATE lfsim_options)
