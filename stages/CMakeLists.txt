# One folder per stage; robot/ is the library the stages share.
set(DEMOPLAN_STAGE_DIRS
  robot ingest denoise neighbours embed residual assess lift safeset regions plan)
foreach(stage ${DEMOPLAN_STAGE_DIRS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
