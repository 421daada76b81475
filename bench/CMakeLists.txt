add_library(lambert_bench_common STATIC ray_throughput.cpp bench_scenes.cpp)
target_link_libraries(lambert_bench_common PUBLIC lambert::meshing lambert::core TBB::tbb PRIVATE lambert_warnings)
target_include_directories(lambert_bench_common PUBLIC ${PROJECT_SOURCE_DIR})

add_executable(bench_embree bench_embree.cpp)
target_link_libraries(bench_embree PRIVATE lambert_bench_common nlohmann_json::nlohmann_json lambert_warnings)

add_executable(bench_formfactor bench_formfactor.cpp)
target_link_libraries(bench_formfactor PRIVATE lambert_bench_common lambert::formfactor nlohmann_json::nlohmann_json TBB::tbb lambert_warnings)

add_executable(bench_radiosity bench_radiosity.cpp)
target_link_libraries(bench_radiosity PRIVATE lambert::radiosity lambert::formfactor lambert::meshing lambert::core nlohmann_json::nlohmann_json TBB::tbb lambert_warnings)
target_include_directories(bench_radiosity PRIVATE ${PROJECT_SOURCE_DIR})

add_executable(bench_pathtrace bench_pathtrace.cpp)
target_link_libraries(bench_pathtrace PRIVATE lambert_bench_common lambert::pathtrace nlohmann_json::nlohmann_json lambert_warnings)

add_executable(bench_hierarchical bench_hierarchical.cpp)
target_link_libraries(bench_hierarchical PRIVATE lambert_bench_common lambert::radiosity lambert::formfactor nlohmann_json::nlohmann_json lambert_warnings)

add_executable(bench_stochastic bench_stochastic.cpp)
target_link_libraries(bench_stochastic PRIVATE lambert_bench_common lambert::radiosity nlohmann_json::nlohmann_json lambert_warnings)
