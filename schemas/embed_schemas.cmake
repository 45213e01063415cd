# Writes OUTPUT: a C++ file that returns every schemas/defs/*.json as text.
file(GLOB defs "${DEFS_DIR}/*.json")  # listed in CMakeLists for dependencies
list(SORT defs)
set(body "")
foreach(def ${defs})
  get_filename_component(name ${def} NAME)
  file(READ ${def} text)
  string(APPEND body "    {\"${name}\", R\"demoplan_schema(${text})demoplan_schema\"},\n")
endforeach()
file(WRITE ${OUTPUT}.new "// Generated from schemas/defs; do not edit.\n#include <string>\n#include <utility>\n#include <vector>\nnamespace demoplan {\nstd::vector<std::pair<std::string, std::string>> EmbeddedSchemaFiles() {\n  return {\n${body}  };\n}\n}  // namespace demoplan\n")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${OUTPUT}.new ${OUTPUT})
