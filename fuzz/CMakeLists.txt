# The parsers' entry points for fuzzing, in every build (the test suite replays the corpus
# through them); the libFuzzer programs only with -DSHAKEARRAY_FUZZ=ON and clang.
add_library(shakearray_fuzz_entries STATIC entries.cpp)
target_link_libraries(shakearray_fuzz_entries PUBLIC shakearray_core shakearray_identify shakearray_iterate shakearray_experiments PRIVATE shakearray_warnings PkgConfig::LIBHDF5)
if(SHAKEARRAY_FUZZ)
  target_compile_options(shakearray_fuzz_entries PRIVATE -fsanitize=fuzzer-no-link)
  foreach(target record config lab_text lab_export lab_lvm lab_h5 lab_mat drive suite identify)
    add_executable(fuzz_${target} fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE shakearray_fuzz_entries)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
