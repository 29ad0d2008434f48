# The Python module `vida` (docs/python.md): the pybind11 extension vida._vida, linked to the
# code the vida command runs (cli/api.h), and the pure-Python package around it. Built into
# build/python (PYTHONPATH=build/python) and installed under the prefix's Python folder.
pybind11_add_module(_vida MODULE vida_module.cc)
target_link_libraries(_vida PRIVATE vida_cli_core yaml-cpp)
set(VIDA_PYTHON_BUILD_DIR ${CMAKE_CURRENT_BINARY_DIR}/vida)
set_target_properties(_vida PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${VIDA_PYTHON_BUILD_DIR})

# The pure-Python files, copied beside the extension on every build.
set(VIDA_PYTHON_FILES vida/__init__.py vida/_campaign.py vida/figures.py)
foreach(f ${VIDA_PYTHON_FILES})
  configure_file(${f} ${CMAKE_CURRENT_BINARY_DIR}/${f} COPYONLY)
endforeach()
# Where the build tree's vida command is (vida.run starts it); an installed module finds the
# one in the prefix's bin/ instead.
file(GENERATE OUTPUT ${VIDA_PYTHON_BUILD_DIR}/_build_tree.py
  CONTENT "# Written by CMake: the vida command of this build tree.\nVIDA_EXE = \"$<TARGET_FILE:vida>\"\n")
add_dependencies(_vida vida)

set(VIDA_PYTHON_INSTALL_DIR
  "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
  CACHE STRING "Folder under the prefix for the Python module vida")
install(TARGETS _vida LIBRARY DESTINATION ${VIDA_PYTHON_INSTALL_DIR}/vida COMPONENT python)
install(FILES ${VIDA_PYTHON_FILES} DESTINATION ${VIDA_PYTHON_INSTALL_DIR}/vida COMPONENT python)

# vida-python: the module's Python with the module on its path, in the build tree (build/vida-python,
# what README.md and scripts/demo.sh use) and installed beside vida (bin/vida-python).
set(VIDA_LAUNCHER_PYTHON ${Python3_EXECUTABLE})
set(VIDA_LAUNCHER_SITE python)
configure_file(vida-python.in ${CMAKE_BINARY_DIR}/vida-python @ONLY
  FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
  WORLD_EXECUTE)
set(VIDA_LAUNCHER_SITE ../${VIDA_PYTHON_INSTALL_DIR})
configure_file(vida-python.in ${CMAKE_CURRENT_BINARY_DIR}/vida-python.installed @ONLY)
install(PROGRAMS ${CMAKE_CURRENT_BINARY_DIR}/vida-python.installed DESTINATION bin
  RENAME vida-python COMPONENT python)
