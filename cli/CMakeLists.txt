add_executable(lambert main.cpp flags.cpp cmd_scenes.cpp cmd_mesh.cpp cmd_formfactor.cpp cmd_radiosity.cpp cmd_pathtrace.cpp cmd_compare.cpp)
target_link_libraries(lambert PRIVATE lambert::compare lambert::pathtrace lambert::radiosity lambert::formfactor lambert::meshing lambert::core CLI11::CLI11 nlohmann_json::nlohmann_json lambert_warnings)
target_include_directories(lambert PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(lambert PRIVATE LAMBERT_VERSION="${PROJECT_VERSION}")
