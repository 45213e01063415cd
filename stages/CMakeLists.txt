# The stages of the default graph, one name each, in the order the graph
# lists them (it orders them by their inputs). A stage <folder>[.<variant>]
# is the folder stages/<folder>/ (the report's is reports/), the library
# demoplan::<folder> that folder builds, and <Folder>[<Variant>]Stage() in
# the folder's register_<folder>.cc; variants of one method family
# (embed.svd, embed.isomap, ...) share their folder and registration file.
# pipeline/ derives its sources, links and the graph's list of stages from
# this list.
set(DEMOPLAN_STAGES
  ingest
  denoise
  neighbours.isomap
  neighbours.stisomap
  embed.svd
  embed.isomap
  embed.stisomap
  lift
  safeset
  regions
  plan
  residual
  assess
  report
)
set(DEMOPLAN_STAGE_FOLDERS)
foreach(stage IN LISTS DEMOPLAN_STAGES)
  string(REGEX REPLACE "\\..*" "" folder ${stage})
  list(APPEND DEMOPLAN_STAGE_FOLDERS ${folder})
endforeach()
list(REMOVE_DUPLICATES DEMOPLAN_STAGE_FOLDERS)
set(DEMOPLAN_STAGES ${DEMOPLAN_STAGES} PARENT_SCOPE)
set(DEMOPLAN_STAGE_FOLDERS ${DEMOPLAN_STAGE_FOLDERS} PARENT_SCOPE)

foreach(folder IN LISTS DEMOPLAN_STAGE_FOLDERS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/CMakeLists.txt)
    add_subdirectory(${folder})
  endif()
endforeach()
