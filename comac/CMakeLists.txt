find_package(embree 3 REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)

# The library: everything under comac/ except the command-line entry point.
comac_add_layer(comac_lib DEPS comac_autograd embree PNG::PNG ${CHOLMOD_LIBRARY} EXCLUDE "cli/main\\.cpp$")
target_include_directories(comac_lib PUBLIC $<BUILD_INTERFACE:${CHOLMOD_INCLUDE_DIR}>)
set_target_properties(comac_lib PROPERTIES EXPORT_NAME comac OUTPUT_NAME comac)

add_executable(comac_cli cli/main.cpp)
target_link_libraries(comac_cli PRIVATE comac_lib comac_build_flags)
set_target_properties(comac_cli PROPERTIES OUTPUT_NAME comac)
