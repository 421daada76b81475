lambert_add_test(core
  SOURCES core/math_test.cpp core/rng_test.cpp core/sampling_test.cpp core/ray_scene_test.cpp core/image_test.cpp core/film_test.cpp core/output_file_test.cpp
  DEPS lambert::meshing lambert::core)
lambert_add_test(meshing
  SOURCES meshing/scene_test.cpp meshing/patch_mesh_test.cpp
  DEPS lambert::meshing lambert::core OpenMeshCore)

lambert_add_test(formfactor
  SOURCES formfactor/analytic_test.cpp formfactor/formfactor_test.cpp formfactor/adaptive_test.cpp formfactor/hemisphere_test.cpp formfactor/hemisphere_parts_test.cpp
  DEPS lambert::formfactor lambert::meshing lambert::core)

lambert_add_test(radiosity
  SOURCES radiosity/radiosity_test.cpp radiosity/render_test.cpp radiosity/convergence_test.cpp radiosity/hierarchical_test.cpp radiosity/stochastic_test.cpp
  DEPS lambert::radiosity lambert::formfactor lambert::meshing lambert::core)

lambert_add_test(pathtrace
  SOURCES pathtrace/brdf_test.cpp pathtrace/pathtrace_test.cpp pathtrace/calibration_test.cpp
  DEPS lambert::pathtrace lambert::meshing lambert::core)

# Bad-input corpus: one CTest per file, run through the lambert executable (exit status, the
# one-line message, and no output file left behind). tests/bad_input/expected.txt says what
# each file must produce.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/bad_input/expected.txt _bad_input_lines REGEX "^[^#]")
foreach(line IN LISTS _bad_input_lines)
  string(REGEX MATCH "^[^\t ]+" _file "${line}")
  add_test(NAME "bad input: ${_file}"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_input/check.sh $<TARGET_FILE:lambert> ${CMAKE_CURRENT_SOURCE_DIR}/bad_input ${_file})
endforeach()

# The lambert executable end to end.
add_test(NAME "cli: formfactor" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/formfactor_cli.sh $<TARGET_FILE:lambert>)
add_test(NAME "cli: radiosity" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/radiosity_cli.sh $<TARGET_FILE:lambert>)
add_test(NAME "cli: pathtrace" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/pathtrace_cli.sh $<TARGET_FILE:lambert>)
add_test(NAME "cli: compare" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/compare/compare_cli.sh $<TARGET_FILE:lambert>)
add_test(NAME "cli: demo and its report in Chromium" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/compare/compare_cli.sh $<TARGET_FILE:lambert> demo)
add_test(NAME "cli: compare at 1e5 patches, hierarchical" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/compare/compare_cli.sh $<TARGET_FILE:lambert> large)
add_test(NAME "cli: interruption (SIGINT, SIGTERM)" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/interrupt.sh $<TARGET_FILE:lambert>)
add_test(NAME "cli: same bytes for 1 and 2 threads" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/determinism.sh $<TARGET_FILE:lambert>)

# Under mpirun (2 and 3 ranks on the one machine): the same bytes as one process.
if(LAMBERT_MPI)
  add_test(NAME "cli: formfactor under mpirun, 2 and 3 ranks" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/mpi.sh $<TARGET_FILE:lambert>)
endif()

# The example program, checked against the lambert executable on the same scene.
if(TARGET minimal)
  add_test(NAME "example: minimal.cpp agrees with lambert radiosity"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/examples/minimal.sh $<TARGET_FILE:minimal> $<TARGET_FILE:lambert>)
endif()

# The Python package (build/python/lambert): pytest, one CTest per file, run with the interpreter
# the module was built for; LAMBERT_EXE is the executable its outputs are compared with.
if(LAMBERT_PYTHON)
  foreach(name scene formfactor radiosity pathtrace compare interrupt example)
    add_test(NAME "python: ${name}"
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_${name}.py)
    set_tests_properties("python: ${name}" PROPERTIES
      ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${PROJECT_BINARY_DIR}/python;LAMBERT_EXE=$<TARGET_FILE:lambert>;LAMBERT_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
