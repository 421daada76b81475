# The Python package `lambert`: the compiled module lambert/_lambert (pybind11, over the same
# libraries as the CLI) and the pure-Python lambert/__init__.py, both put in build/python/lambert,
# so that PYTHONPATH=build/python imports it from the build tree; `cmake --install build
# --component python --prefix VENV` puts it into a virtual environment's site-packages.
pybind11_add_module(_lambert MODULE scene_bindings.cpp compute_bindings.cpp)
target_link_libraries(_lambert PRIVATE lambert::compare lambert::pathtrace lambert::radiosity lambert::formfactor lambert::meshing
                                       lambert::core nlohmann_json::nlohmann_json lambert_warnings)
target_include_directories(_lambert PRIVATE ${PROJECT_SOURCE_DIR})
set(_package ${PROJECT_BINARY_DIR}/python/lambert)
set_target_properties(_lambert PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${_package})

set(_sources __init__.py)
set(_copies "")
foreach(f IN LISTS _sources)
  add_custom_command(OUTPUT ${_package}/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/lambert/${f} ${_package}/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lambert/${f})
  list(APPEND _copies ${_package}/${f})
endforeach()
add_custom_target(lambert_python_files ALL DEPENDS ${_copies})

set(_site lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages/lambert)
install(TARGETS _lambert LIBRARY DESTINATION ${_site} COMPONENT python EXCLUDE_FROM_ALL)
install(FILES ${_copies} DESTINATION ${_site} COMPONENT python EXCLUDE_FROM_ALL)
