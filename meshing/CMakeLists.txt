# Built-in scenes: scenes/*.json, embedded in the library at build time.
set(LAMBERT_SCENE_FILES
  cornell.json furnace_box.json parallel_squares.json parallel_squares_0.5.json parallel_squares_2.json
  perpendicular_squares.json coaxial_disks.json sphere_interior.json obstructed_squares.json)
list(TRANSFORM LAMBERT_SCENE_FILES PREPEND ${PROJECT_SOURCE_DIR}/scenes/)
set(_embedded ${PROJECT_BINARY_DIR}/generated/builtin_scenes.cpp)
list(JOIN LAMBERT_SCENE_FILES "|" _scene_arg)  # a ';' list would be split by add_custom_command
add_custom_command(
  OUTPUT ${_embedded}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${_embedded} "-DSCENES=${_scene_arg}" -P ${PROJECT_SOURCE_DIR}/cmake/embed_scenes.cmake
  DEPENDS ${LAMBERT_SCENE_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_scenes.cmake
  COMMENT "Embedding built-in scenes"
  VERBATIM)
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/generated)

lambert_add_module(meshing
  SOURCES camera.cpp scene.cpp scene_json.cpp load_obj.cpp load_vs3.cpp load_off.cpp load_ply.cpp primitives.cpp validate.cpp
          patch_mesh.cpp cgal_remesh.cpp ${_embedded}
  PUBLIC_DEPS lambert::core
  PRIVATE_DEPS OpenMeshCore CGAL::CGAL nlohmann_json::nlohmann_json)
