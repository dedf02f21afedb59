# libFuzzer targets: one binary fuzz_<name> per fuzz_<name>.cpp (in build-fuzz/bin/), its seed
# corpus in corpus/<name>/. The libraries of this build tree carry the coverage instrumentation
# (-fsanitize=fuzzer-no-link) and ASan + UBSan; each target links the libFuzzer runtime.
file(GLOB fuzz_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${fuzz_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE comac_lib comac_build_flags)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()

# Writes the valid and broken seed inputs with comac's own writers (run by hand; the files are
# kept in corpus/): make_fuzz_seeds <corpus dir>.
add_executable(make_fuzz_seeds make_fuzz_seeds.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE comac_lib comac_build_flags)
