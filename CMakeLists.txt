cmake_minimum_required(VERSION 3.25)
project(lambert VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LAMBERT_BUILD_TESTS "Build the Catch2 tests"        ${PROJECT_IS_TOP_LEVEL})
option(LAMBERT_BUILD_BENCH "Build the benchmarks"          ${PROJECT_IS_TOP_LEVEL})
option(LAMBERT_BUILD_EXAMPLES "Build the example programs" ${PROJECT_IS_TOP_LEVEL})
option(LAMBERT_WERROR      "Treat warnings as errors"      OFF)
option(LAMBERT_SANITIZE    "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

option(LAMBERT_FUZZ        "Build the libFuzzer targets in fuzz/ (clang)" OFF)
option(LAMBERT_PYTHON      "Build the Python module (pybind11) into build/python/lambert" ${PROJECT_IS_TOP_LEVEL})
option(LAMBERT_MPI         "Let lambert formfactor share its rows across MPI ranks (Open MPI)" ON)
if(LAMBERT_MPI AND (LAMBERT_SANITIZE OR LAMBERT_FUZZ))
  # Open MPI's own allocations are reported as leaks; the sanitized build tests one process.
  message(STATUS "LAMBERT_MPI is off in sanitizer and fuzz builds")
  set(LAMBERT_MPI OFF)
endif()
if(LAMBERT_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)    # target: MPI::MPI_CXX
endif()
if(LAMBERT_PYTHON AND (LAMBERT_SANITIZE OR LAMBERT_FUZZ))
  # A sanitized extension cannot be loaded into an unsanitized python3.
  message(STATUS "LAMBERT_PYTHON is off in sanitizer and fuzz builds")
  set(LAMBERT_PYTHON OFF)
endif()
if(LAMBERT_PYTHON)
  # The static libraries go into a shared module. Without semantic interposition, -fPIC code
  # still inlines and calls directly the library's own global functions (no symbol of ours is
  # meant to be replaced at load time).
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)
  # Debian's interpreter, whose python3-numpy, -scipy and -pybind11 the module is for (a python3
  # earlier on PATH, pyenv's say, has none of them); -DPython_EXECUTABLE=... for another.
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
  endif()
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG REQUIRED)
endif()
if(LAMBERT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "LAMBERT_FUZZ needs clang (CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(LAMBERT_SANITIZE)
  # Every target, tests and the executable alike; a finding stops the program (no recovery).
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

find_package(embree 3 REQUIRED)                 # target: embree
find_package(OpenMesh REQUIRED)                 # targets: OpenMeshCore, OpenMeshTools
find_package(CGAL REQUIRED)                     # target: CGAL::CGAL
find_package(Eigen3 3.3 REQUIRED NO_MODULE)     # NO_MODULE: CGAL's FindEigen3 defines no Eigen3::Eigen
find_package(glm REQUIRED)                      # target: glm::glm
find_package(OpenImageIO REQUIRED)              # target: OpenImageIO::OpenImageIO
find_package(TBB REQUIRED)                      # target: TBB::tbb
find_package(CLI11 REQUIRED)                    # target: CLI11::CLI11
find_package(nlohmann_json REQUIRED)            # target: nlohmann_json::nlohmann_json

# Debian's OpenImageIO target lists /usr/include/opencv4 as an include directory, which only
# exists when OpenCV's headers are installed; CMake then refuses to generate. Keep the
# directories that exist.
get_target_property(_oiio_inc OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
if(_oiio_inc)
  set(_oiio_kept "")
  foreach(_dir IN LISTS _oiio_inc)
    if(EXISTS "${_dir}" OR _dir MATCHES "^\\$<")
      list(APPEND _oiio_kept "${_dir}")
    endif()
  endforeach()
  set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_kept}")
endif()

include(cmake/warnings.cmake)
include(cmake/lambert_module.cmake)

add_subdirectory(core)
add_subdirectory(meshing)
add_subdirectory(formfactor)
add_subdirectory(radiosity)
add_subdirectory(pathtrace)
add_subdirectory(compare)
add_subdirectory(cli)
if(LAMBERT_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(LAMBERT_PYTHON)
  add_subdirectory(python)
endif()

if(LAMBERT_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2 REQUIRED)
  include(Catch)
  add_subdirectory(tests)
endif()
if(LAMBERT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(LAMBERT_FUZZ)
  add_subdirectory(fuzz)
endif()
