lambert_add_module(radiosity
  SOURCES system.cpp render.cpp solvers.cpp hierarchy.cpp links.cpp hierarchical.cpp stochastic.cpp describe.cpp direct.cpp jacobi.cpp gauss_seidel.cpp southwell.cpp bicgstab.cpp
  PUBLIC_DEPS lambert::formfactor lambert::meshing lambert::core Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS TBB::tbb)
target_compile_options(lambert_radiosity PRIVATE -fopenmp-simd)
