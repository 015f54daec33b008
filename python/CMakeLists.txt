# The Python module (docs/PYTHON.md): build/<preset>/python/flexarm/ holds __init__.py and the compiled
# _flexarm, so that PYTHONPATH=build/release/python /usr/bin/python3 -c "import flexarm" works after the
# build. Built against Debian's /usr/bin/python3 (with its numpy), not the first python3 on PATH.
set(_py ${PROJECT_BINARY_DIR}/python/flexarm)
pybind11_add_module(flexarm_python MODULE NO_EXTRAS ${PROJECT_SOURCE_DIR}/src/python/flexarm_module.cpp)
set_target_properties(flexarm_python PROPERTIES OUTPUT_NAME _flexarm LIBRARY_OUTPUT_DIRECTORY ${_py})
target_link_libraries(flexarm_python PRIVATE flexarm::flexarm flexarm_options)
target_compile_definitions(flexarm_python PRIVATE FLEXARM_VERSION="${PROJECT_VERSION}")
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/flexarm/__init__.py ${_py}/__init__.py COPYONLY)
# cmake --install: where Debian's python3 finds packages (/usr/local/lib/python3.11/dist-packages under /usr/local).
set(FLEXARM_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages" CACHE STRING
    "Install folder of the flexarm Python package, relative to the prefix")
install(TARGETS flexarm_python LIBRARY DESTINATION ${FLEXARM_PYTHON_INSTALL_DIR}/flexarm)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/flexarm/__init__.py DESTINATION ${FLEXARM_PYTHON_INSTALL_DIR}/flexarm)
