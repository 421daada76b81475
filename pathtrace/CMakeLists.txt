lambert_add_module(pathtrace
  SOURCES brdf.cpp trace_scene.cpp path.cpp bdpt.cpp render.cpp variance.cpp
  PUBLIC_DEPS lambert::meshing lambert::core TBB::tbb)
