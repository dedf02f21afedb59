# One Google Benchmark binary per layer; bench/common holds the shared main (it records the
# instruction set and thread count in the JSON context).
function(comac_add_bench layer lib)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*.cpp)
  add_executable(bench_${layer} ${srcs} ${CMAKE_CURRENT_SOURCE_DIR}/common/bench_main.cpp)
  target_include_directories(bench_${layer} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(bench_${layer} PRIVATE ${lib} benchmark::benchmark comac_build_flags)
endfunction()
comac_add_bench(kernels comac_kernels)
comac_add_bench(sparse_conv comac_autograd)
comac_add_bench(comac comac_lib)

# The sparse benchmarks read ../shared/data; the hash-table comparison links absl and tsl here only.
find_package(absl REQUIRED)
find_package(tsl-robin-map REQUIRED)
target_link_libraries(bench_sparse_conv PRIVATE absl::flat_hash_map absl::hash tsl::robin_map)
foreach(b bench_sparse_conv bench_comac)
  target_compile_definitions(${b} PRIVATE COMAC_SHARED_DATA_DEFAULT="${PROJECT_SOURCE_DIR}/../shared/data")
endforeach()
# BM_MethodFrame reads the committed source model, checkpoints/embedded/source.ckpt.
target_compile_definitions(bench_comac PRIVATE COMAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
