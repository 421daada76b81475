lambert_add_module(core
  SOURCES interrupt.cpp sampling.cpp image_io.cpp output_file.cpp progress.cpp memory.cpp film.cpp ray_scene.cpp brute_force_visibility.cpp
  PUBLIC_DEPS glm::glm TBB::tbb
  PRIVATE_DEPS embree OpenImageIO::OpenImageIO)
