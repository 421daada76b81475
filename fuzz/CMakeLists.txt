# libFuzzer targets, one per input parser (configure with clang and -DLAMBERT_FUZZ=ON;
# scripts/fuzz.sh does). The libraries are built with -fsanitize=fuzzer-no-link,address,undefined
# (top-level CMakeLists.txt); each target links libFuzzer's main.
foreach(target scene_json obj mesh vs3 matrix_market)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE lambert::formfactor lambert::meshing lambert::core)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
