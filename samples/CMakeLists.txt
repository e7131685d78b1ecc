add_subdirectory(gridlight)
