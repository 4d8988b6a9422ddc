# libFuzzer harnesses (README.md here), built with -DDPBA_FUZZ=ON by clang.
add_library(dpba_fuzz_files STATIC fuzz_files.cc)
target_link_libraries(dpba_fuzz_files PUBLIC dpba_test_support)

add_custom_target(fuzz_harnesses)
# dpba_add_fuzzer(<name> <source> LINK <libraries>...)
function(dpba_add_fuzzer name source)
  cmake_parse_arguments(PARSE_ARGV 2 FUZZ "" "" "LINK")
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${FUZZ_LINK} dpba_fuzz_files)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_harnesses ${name})
endfunction()

dpba_add_fuzzer(map_reader_fuzz map_reader_fuzz.cc LINK dpba_map)
dpba_add_fuzzer(config_fuzz config_fuzz.cc LINK dpba_master_lib)
dpba_add_fuzzer(messages_fuzz messages_fuzz.cc LINK dpba_master_lib)
dpba_add_fuzzer(sequence_lists_fuzz sequence_lists_fuzz.cc LINK dpba_import_lib)

# messages_fuzz's seeds, written from the proto tests' samples.
add_executable(messages_fuzz_seeds messages_fuzz_seeds.cc)
target_link_libraries(messages_fuzz_seeds PRIVATE dpba_proto_samples)
add_dependencies(fuzz_harnesses messages_fuzz_seeds)
