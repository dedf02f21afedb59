cmake_minimum_required(VERSION 3.25)
project(comac VERSION 0.1.0 LANGUAGES C CXX)

# ---- options ---------------------------------------------------------------
option(COMAC_NATIVE "Compile for this machine's CPU (-march=native)" ON)
set(COMAC_MARCH "" CACHE STRING "The target device's -march or (on ARM, for a CPU name such as cortex-a72) -mcpu when COMAC_NATIVE is OFF or cross-compiling (empty: the target's portable baseline)")
option(COMAC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(COMAC_BUILD_BENCH "Build the Google Benchmark binaries" ON)
option(COMAC_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(COMAC_FUZZ "Build the libFuzzer targets in fuzz/ (clang; the libraries get -fsanitize=fuzzer-no-link,address,undefined)" OFF)
set(COMAC_TEST_SCOPE "all" CACHE STRING "Which test suites to build: all, or kernels (tensor + kernels only)")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Release: -O3, and never -ffast-math (the kernels rely on IEEE semantics for NaN guards).
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
# The target's flags: -march=native on the build machine; otherwise COMAC_MARCH, or the target's
# portable baseline (a cross toolchain file under cmake/toolchains/ names its own; x86-64 when
# none is named). On ARM a COMAC_MARCH that is not an architecture (armv*) is a CPU, for -mcpu.
# A cross build ignores COMAC_NATIVE: the compiler does not run on the target.
if(CMAKE_CROSSCOMPILING AND COMAC_NATIVE)
  message(STATUS "comac: cross-compiling, so COMAC_NATIVE is ignored (COMAC_MARCH names the target's CPU)")
endif()
set(comac_is_arm FALSE)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64|arm)")
  set(comac_is_arm TRUE)
endif()
if(COMAC_NATIVE AND NOT CMAKE_CROSSCOMPILING)
  set(COMAC_ARCH_FLAGS -march=native)
  set(COMAC_ARCH_NAME "native")
elseif(COMAC_MARCH)
  if(comac_is_arm AND NOT COMAC_MARCH MATCHES "^armv")
    set(COMAC_ARCH_FLAGS -mcpu=${COMAC_MARCH})
  else()
    set(COMAC_ARCH_FLAGS -march=${COMAC_MARCH})
  endif()
  set(COMAC_ARCH_NAME "${COMAC_MARCH}")
elseif(COMAC_TARGET_BASELINE_FLAGS)
  set(COMAC_ARCH_FLAGS ${COMAC_TARGET_BASELINE_FLAGS})
  set(COMAC_ARCH_NAME "${COMAC_TARGET_BASELINE_NAME}")
elseif(comac_is_arm OR NOT CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(COMAC_ARCH_FLAGS "")  # the compiler's own default for this target
  set(COMAC_ARCH_NAME "${CMAKE_SYSTEM_PROCESSOR} (compiler default)")
else()
  set(COMAC_ARCH_FLAGS -march=x86-64)
  set(COMAC_ARCH_NAME "x86-64 (portable, SSE2)")
endif()
# 32-bit ARM: the FPU and float ABI go with any -march/-mcpu (the armhf toolchain file sets them).
if(COMAC_TARGET_FPU_FLAGS AND NOT (COMAC_NATIVE AND NOT CMAKE_CROSSCOMPILING))
  list(APPEND COMAC_ARCH_FLAGS ${COMAC_TARGET_FPU_FLAGS})
  list(REMOVE_DUPLICATES COMAC_ARCH_FLAGS)
endif()
message(STATUS "comac: target ${CMAKE_SYSTEM_PROCESSOR}, flags ${COMAC_ARCH_FLAGS}")

# The optional parts, on where their packages are found: the simulator (comac_sim, Embree 3) and
# LAME's solver (comac_lame, CHOLMOD). Off (a device build), the core, the C API, their tests and
# the C API example build without them, and the installed package offers only what was built.
find_package(embree 3 QUIET)
find_library(CHOLMOD_LIBRARY cholmod)
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
set(comac_have_cholmod OFF)
if(CHOLMOD_LIBRARY AND CHOLMOD_INCLUDE_DIR)
  set(comac_have_cholmod ON)
endif()
option(COMAC_WITH_SIM "Build the simulator (comac_sim; needs Embree 3)" ${embree_FOUND})
option(COMAC_WITH_LAME "Build LAME's solver (comac_lame; needs CHOLMOD)" ${comac_have_cholmod})
if(COMAC_WITH_SIM AND NOT embree_FOUND)
  message(FATAL_ERROR "COMAC_WITH_SIM is ON but Embree 3 was not found (install libembree-dev, or -DCOMAC_WITH_SIM=OFF)")
endif()
if(COMAC_WITH_LAME AND NOT comac_have_cholmod)
  message(FATAL_ERROR "COMAC_WITH_LAME is ON but CHOLMOD was not found (install libsuitesparse-dev, or -DCOMAC_WITH_LAME=OFF)")
endif()
# The command-line tool runs the simulator and every method: it needs both.
set(COMAC_WITH_TOOL OFF)
if(COMAC_WITH_SIM AND COMAC_WITH_LAME)
  set(COMAC_WITH_TOOL ON)
endif()
message(STATUS "comac: simulator ${COMAC_WITH_SIM}, LAME ${COMAC_WITH_LAME}, command-line tool ${COMAC_WITH_TOOL}")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Threads REQUIRED)
# libpng is the comac layer's (its pictures). A target without it (riscv64 on Debian 12, which
# has no riscv64 packages) can still build and test the tensor and kernels layers:
# COMAC_TEST_SCOPE=kernels then leaves out the layers above them and the install.
find_package(PNG)
set(comac_all_layers ON)
if(NOT PNG_FOUND)
  if(NOT COMAC_TEST_SCOPE STREQUAL "kernels")
    message(FATAL_ERROR "libpng was not found (install libpng-dev), or configure with -DCOMAC_TEST_SCOPE=kernels for the tensor and kernels layers only")
  endif()
  set(comac_all_layers OFF)
  message(STATUS "comac: no libpng: the tensor and kernels layers only (COMAC_TEST_SCOPE=kernels)")
endif()

# Flags every comac target shares (kept off the exported interface except the arch flag).
add_library(comac_build_flags INTERFACE)
# -fno-trapping-math: no comac code enables floating-point exceptions, and without it GCC will
# not if-convert a select that feeds arithmetic (the operation "could trap"), so loops such as
# fast_exp's clamp-then-polynomial stayed scalar under SSE2. It changes no value: every operation
# still rounds as IEEE says, NaN and infinity included (that is -ffinite-math-only, not this).
target_compile_options(comac_build_flags INTERFACE -Wall -Wextra -Wno-unused-parameter ${COMAC_ARCH_FLAGS}
  -fno-trapping-math $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized> $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm)" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC notes on ARM that passing a struct with an empty base (the settings' JsonSettings) by value
  # changed ABI in GCC 10.1: it matters only beside objects built by an older GCC, which none is.
  target_compile_options(comac_build_flags INTERFACE -Wno-psabi)
endif()
if(COMAC_SANITIZE OR COMAC_FUZZ)
  # -fno-sanitize-recover: undefined behaviour aborts (fails the test or is a fuzz finding).
  target_compile_options(comac_build_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined -g1)
  target_link_options(comac_build_flags INTERFACE -fsanitize=address,undefined)
endif()
if(COMAC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "COMAC_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  # Coverage instrumentation for libFuzzer in every library; the fuzz targets link the runtime.
  target_compile_options(comac_build_flags INTERFACE -fsanitize=fuzzer-no-link)
endif()
# 32-bit ARM: GCC notes at every std::pair<double, double> passed by value that GCC 10 changed
# how it is passed; comac's libraries are built by one compiler, so the note is noise.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^arm" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(comac_build_flags INTERFACE -Wno-psabi)
endif()
target_compile_definitions(comac_build_flags INTERFACE COMAC_ARCH_NAME="${COMAC_ARCH_NAME}"
  COMAC_VERSION="${PROJECT_VERSION}")
set_target_properties(comac_build_flags PROPERTIES EXPORT_NAME build_flags)

# Before the libraries: their install include path uses CMAKE_INSTALL_INCLUDEDIR.
include(GNUInstallDirs)
include(cmake/comac_library.cmake)

# ---- the layers, each one library, imports pointing down only ---------------
add_subdirectory(tensor)
add_subdirectory(kernels)
if(comac_all_layers)
  add_subdirectory(sparse_conv)
  add_subdirectory(autograd)
  add_subdirectory(comac)
endif()

if(COMAC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(COMAC_BUILD_BENCH AND comac_all_layers)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(COMAC_FUZZ)
  add_subdirectory(fuzz)
endif()

# ---- install as a CMake package: find_package(comac [COMPONENTS core sim lame capi]) ----
if(NOT comac_all_layers)
  return()  # a kernels-only build installs nothing
endif()
# One export set per part, so that the package config loads comac::sim only where Embree is
# found and comac::lame only where CHOLMOD is (cmake/comacConfig.cmake.in).
include(CMakePackageConfigHelpers)
set(comac_export_Core comac_tensor comac_kernels comac_sparse_conv comac_autograd comac_core)
set(comac_export_Sim comac_sim)
set(comac_export_Lame comac_lame)
set(comac_export_Capi comac_capi)
set(comac_export_All comac_tool comac_lib)
set(comac_parts Core Capi)
if(COMAC_WITH_SIM)
  list(APPEND comac_parts Sim)
endif()
if(COMAC_WITH_LAME)
  list(APPEND comac_parts Lame)
endif()
if(COMAC_WITH_TOOL)
  list(APPEND comac_parts All)
endif()
foreach(part IN LISTS comac_parts)
  install(TARGETS ${comac_export_${part}}
          EXPORT comac${part}Targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(EXPORT comac${part}Targets NAMESPACE comac:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/comac)
endforeach()
if(COMAC_WITH_TOOL)
  install(TARGETS comac_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
# Headers of the parts not built are not installed.
set(comac_header_excludes)
if(NOT COMAC_WITH_SIM)
  list(APPEND comac_header_excludes REGEX "/data/sim$" EXCLUDE)
endif()
if(NOT COMAC_WITH_LAME)
  list(APPEND comac_header_excludes REGEX "/methods/lame$" EXCLUDE)
endif()
if(NOT COMAC_WITH_TOOL)
  list(APPEND comac_header_excludes REGEX "/cli$" EXCLUDE REGEX "/register_all\\.h$" EXCLUDE)
endif()
foreach(layer tensor kernels sparse_conv autograd comac)
  install(DIRECTORY ${layer}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/comac/${layer}
          FILES_MATCHING PATTERN "*.h" ${comac_header_excludes})
endforeach()
configure_package_config_file(cmake/comacConfig.cmake.in ${CMAKE_BINARY_DIR}/comacConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/comac)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/comacConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/comacConfig.cmake ${CMAKE_BINARY_DIR}/comacConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/comac)
