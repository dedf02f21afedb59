# comac_add_layer(target DEPS ... [DIR subfolder] [EXCLUDE regex]): one static library per
# top-level folder (or per DIR under it), built from every .cpp in it (recursively), so adding
# a file needs no CMake edit.
function(comac_add_layer target)
  cmake_parse_arguments(ARG "" "EXCLUDE;DIR" "DEPS" ${ARGN})
  set(dir ${CMAKE_CURRENT_SOURCE_DIR})
  if(ARG_DIR)
    set(dir ${dir}/${ARG_DIR})
  endif()
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${dir}/*.cpp)
  if(ARG_EXCLUDE)
    list(FILTER srcs EXCLUDE REGEX "${ARG_EXCLUDE}")
  endif()
  if(NOT srcs)  # a layer with headers only (or none yet)
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE
      $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/comac>)
    target_link_libraries(${target} INTERFACE ${ARG_DEPS})
    return()
  endif()
  add_library(${target} STATIC ${srcs})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/comac>)
  target_link_libraries(${target} PUBLIC ${ARG_DEPS})
  target_link_libraries(${target} PRIVATE $<BUILD_INTERFACE:comac_build_flags>)
  target_compile_options(${target} PUBLIC ${COMAC_ARCH_FLAGS})
endfunction()
