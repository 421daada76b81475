# The report generator is compiled in, so that `lambert compare` works wherever the executable is.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/report.py LAMBERT_REPORT_SCRIPT)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/report.py)
file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/generated/report_script.cpp
  CONTENT "namespace lambert::compare {\nextern const char *const kReportScript;\nconst char *const kReportScript = R\"lambert_report(@LAMBERT_REPORT_SCRIPT@)lambert_report\";\n}\n"
  @ONLY)

lambert_add_module(compare
  SOURCES compare.cpp report_runner.cpp ${PROJECT_BINARY_DIR}/generated/report_script.cpp
  PUBLIC_DEPS lambert::pathtrace lambert::radiosity lambert::formfactor lambert::meshing lambert::core
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
