# apm._engine: the engine in-process for Python (docs/PYTHON.md). python/apm/engine.py
# wraps it; the dev build puts it in build/python/apm/ (found through the .pth that
# scripts/setup.sh writes), `pip install .` (pyproject.toml) into the installed package.
pybind11_add_module(_engine MODULE engine_module.cpp)
# Linked into a shared object: the embedded kernels too (the engine's modules are, by
# apm_module).
set_target_properties(apm_kernels PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(_engine PRIVATE apm_job apm_log)
target_compile_options(_engine PRIVATE -Wall -Wextra)
set_target_properties(_engine PROPERTIES LIBRARY_OUTPUT_DIRECTORY
                                         ${CMAKE_BINARY_DIR}/python/apm)
install(TARGETS _engine LIBRARY DESTINATION apm COMPONENT python)
