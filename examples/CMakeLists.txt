# Example programs: the library used through its own headers, as a user's program would.
add_executable(minimal minimal.cpp)
target_link_libraries(minimal PRIVATE lambert::radiosity lambert::formfactor lambert::meshing lambert::core)
