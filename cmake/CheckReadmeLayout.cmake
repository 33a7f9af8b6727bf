# cmake -DREADME=<README.md> -DGRAPH=<dependencies.md> -P CheckReadmeLayout.cmake
# Fails unless the README's layout table has a row for every folder of the
# generated dependency graph.
file(READ "${README}" readme)
file(STRINGS "${GRAPH}" rows REGEX "^\\| `[a-z_]+/` \\|")
set(missing "")
foreach(row IN LISTS rows)
  string(REGEX MATCH "^\\| `([a-z_]+)/`" _ "${row}")
  set(folder "${CMAKE_MATCH_1}")
  string(FIND "${readme}" "| `${folder}/` |" at)
  if(at EQUAL -1)
    list(APPEND missing ${folder})
  endif()
endforeach()
if(missing)
  message(FATAL_ERROR "README.md's layout table has no row for: ${missing} (docs/dependencies.md lists them)")
endif()
list(LENGTH rows n)
message(STATUS "README.md's layout names all ${n} folders of docs/dependencies.md")
