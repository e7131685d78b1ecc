# The SDK core, one target per module, in dependency order. A module joins the build once its
# folder has a CMakeLists.txt.
foreach(module core geometry mesh calibration sim structured_light features tracking)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
