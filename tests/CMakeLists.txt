find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per layer, from every .cpp under tests/<layer>/; each test is labelled
# with its layer so that a portable build can run `ctest -L kernels`.
# EXCLUDE: a regex of sources left out (the tests of a part that is not built).
function(comac_add_test_suite layer lib)
  cmake_parse_arguments(ARG "" "EXCLUDE" "" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*.cpp)
  if(ARG_EXCLUDE)
    list(FILTER srcs EXCLUDE REGEX "${ARG_EXCLUDE}")
  endif()
  if(NOT srcs)
    return()
  endif()
  add_executable(test_${layer} ${srcs})
  target_link_libraries(test_${layer} PRIVATE ${lib} comac_test_support GTest::gtest comac_build_flags)
  target_sources(test_${layer} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support/gtest_main.cpp)
  gtest_discover_tests(test_${layer} PROPERTIES LABELS ${layer}
    ENVIRONMENT "COMAC_SHARED_DATA=${PROJECT_SOURCE_DIR}/../shared/data" DISCOVERY_TIMEOUT 60)
endfunction()

file(GLOB support_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
list(FILTER support_srcs EXCLUDE REGEX "gtest_main\\.cpp$")
add_library(comac_test_support STATIC ${support_srcs})
target_include_directories(comac_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(comac_test_support PUBLIC comac_tensor GTest::gtest PRIVATE comac_build_flags)

comac_add_test_suite(tensor comac_tensor)
comac_add_test_suite(kernels comac_kernels)
if(COMAC_TEST_SCOPE STREQUAL "all")
  # The sparse conv tests hold the engine against an independent CHOLMOD oracle where CHOLMOD is
  # found (a device's sysroot usually has none: those cases are left out there).
  if(comac_have_cholmod)
    comac_add_test_suite(sparse_conv comac_sparse_conv)
    target_link_libraries(test_sparse_conv PRIVATE ${CHOLMOD_LIBRARY})
    target_include_directories(test_sparse_conv PRIVATE ${CHOLMOD_INCLUDE_DIR})
  else()
    comac_add_test_suite(sparse_conv comac_sparse_conv EXCLUDE "/test_conv_cholmod\\.cpp$")
  endif()
  comac_add_test_suite(autograd comac_autograd)
  # Without the simulator, LAME or the tool (a device build), the suite is the core's and the C
  # API's: the tests of the parts not built are left out, and test_baselines drops "lame".
  set(comac_test_excludes)
  if(NOT COMAC_WITH_SIM)
    list(APPEND comac_test_excludes "/data/test_(embree_packets|simulator|probe|stream_config|poses_simulated)\\.cpp$")
  endif()
  if(NOT COMAC_WITH_LAME)
    list(APPEND comac_test_excludes "/test_(lame|settings_schema)\\.cpp$")
  endif()
  if(COMAC_WITH_TOOL)
    comac_add_test_suite(comac comac_lib)
  else()
    list(APPEND comac_test_excludes "/(register_libraries|test_method_registry|test_table_plan|test_table_report_cost_gain|test_run_args)\\.cpp$")
    list(JOIN comac_test_excludes "|" comac_test_exclude)
    comac_add_test_suite(comac "comac_core;comac_capi" EXCLUDE "${comac_test_exclude}")
  endif()
  target_compile_definitions(test_comac PRIVATE COMAC_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"  # test_build_commit.cpp
                                                COMAC_TEST_WITH_LAME=$<BOOL:${COMAC_WITH_LAME}>)
  # The simulator's tests once more under each Embree ISA (COMAC_EMBREE_ISA), with every ray
  # packet's lanes poisoned until filled (COMAC_SIM_POISON_RAYS): Embree takes another kernel
  # path per ISA, and a lane left undefined trips some of them only. An ISA this CPU lacks
  # skips its run (tests/comac/data/test_embree_packets.cpp).
  if(COMAC_WITH_SIM AND NOT CMAKE_CROSSCOMPILING)
    foreach(isa default sse2 sse4.2 avx avx2 avx512)
      gtest_discover_tests(test_comac TEST_PREFIX "embree_${isa}."
        TEST_FILTER "EmbreePackets.*:Simulator.*:Probe.*:SemanticKittiLayout.*"
        EXTRA_ARGS --comac-env=COMAC_EMBREE_ISA=${isa} --comac-env=COMAC_SIM_POISON_RAYS=1
        PROPERTIES LABELS embree ENVIRONMENT "COMAC_SHARED_DATA=${PROJECT_SOURCE_DIR}/../shared/data"
        DISCOVERY_TIMEOUT 60)
    endforeach()
  endif()
endif()

# The C API example: the install test's C consumer, built in the tree too so that a device build
# (and its emulator) runs it: the committed embedded checkpoint, a hand-made frame, checks.
if(COMAC_TEST_SCOPE STREQUAL "all")
  add_executable(capi_example install/consumer_c.c)
  target_link_libraries(capi_example PRIVATE comac_capi m)
  if(CMAKE_CROSSCOMPILING)
    # Smaller configuration under emulation: one adapted frame of the embedded preset, not two
    # (each is a whole CoMAC frame, about a minute under qemu).
    add_test(NAME CapiExampleOneFrame COMMAND capi_example ${PROJECT_SOURCE_DIR}/checkpoints/embedded/source.ckpt 1)
    set_tests_properties(CapiExampleOneFrame PROPERTIES LABELS capi)
  else()
    add_test(NAME CapiExample COMMAND capi_example ${PROJECT_SOURCE_DIR}/checkpoints/embedded/source.ckpt)
    set_tests_properties(CapiExample PROPERTIES LABELS capi)
  endif()
endif()

# Data portability (tests/portable): the committed checkpoint and a state and predictions
# recorded on x86-64 (tests/portable/x86_64) load here with the same predictions within
# tolerance; this target's own state and predictions go to portable/ in the build tree, for
# the way back (scripts/cross.sh checks them on x86-64).
if(COMAC_TEST_SCOPE STREQUAL "all")
  add_executable(capi_predictions portable/capi_predictions.c)
  target_link_libraries(capi_predictions PRIVATE comac_capi m)
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/portable)
  add_test(NAME PortableFromX86 COMMAND capi_predictions check ${PROJECT_SOURCE_DIR}/checkpoints/embedded/source.ckpt
                                        ${CMAKE_CURRENT_SOURCE_DIR}/portable/x86_64 ${CMAKE_BINARY_DIR}/portable)
  set_tests_properties(PortableFromX86 PROPERTIES LABELS "capi;portable")
endif()

# The library installs as a CMake package that another project can find_package() and link (run
# on the build machine: a cross build installs for the target).
if(COMAC_TEST_SCOPE STREQUAL "all" AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME InstallAndFindPackage
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/check_install.sh ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/install)
  set_tests_properties(InstallAndFindPackage PROPERTIES LABELS install)
endif()

# Reliability: SIGKILL at random moments, resume, results bit-identical to an uninterrupted run.
# These drive the command-line tool (COMAC_WITH_TOOL).
if(NOT COMAC_WITH_TOOL)
  return()
endif()
if(COMAC_TEST_SCOPE STREQUAL "all")
  add_test(NAME KillAndResume
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reliability/kill_resume.sh $<TARGET_FILE:comac_cli>
                   ${CMAKE_CURRENT_SOURCE_DIR}/reliability)
  set_tests_properties(KillAndResume PROPERTIES LABELS reliability TIMEOUT 600)
  # Latte (beyond the paper) carries its window of past frames in the state.
  add_test(NAME KillAndResumeLatte
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reliability/kill_resume.sh $<TARGET_FILE:comac_cli>
                   ${CMAKE_CURRENT_SOURCE_DIR}/reliability latte)
  set_tests_properties(KillAndResumeLatte PROPERTIES LABELS reliability TIMEOUT 600)
endif()
if(COMAC_TEST_SCOPE STREQUAL "all")
  add_test(NAME Soak COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reliability/soak.sh $<TARGET_FILE:comac_cli>
                             ${CMAKE_CURRENT_SOURCE_DIR}/reliability WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(Soak PROPERTIES LABELS soak TIMEOUT 7200)
  # The same checks over two laps of the replayed stream at two threads (the warm-up is the
  # first lap; windows of half a lap compare the same frames of both laps). Alone, so that
  # its ms/frame check does not time other tests.
  add_test(NAME SoakShort COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reliability/soak.sh $<TARGET_FILE:comac_cli>
                                  ${CMAKE_CURRENT_SOURCE_DIR}/reliability --laps 2 --window 120 --threads 2
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(SoakShort PROPERTIES LABELS soak-short TIMEOUT 900 RUN_SERIAL TRUE)
  add_test(NAME SoakGuards COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reliability/soak_guards.sh $<TARGET_FILE:comac_cli>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(SoakGuards PROPERTIES LABELS soak-short TIMEOUT 900)
endif()
if(COMAC_TEST_SCOPE STREQUAL "all")
  add_test(NAME ThreadControl COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reliability/threads.sh $<TARGET_FILE:comac_cli>
                                      ${CMAKE_CURRENT_SOURCE_DIR}/reliability)
  set_tests_properties(ThreadControl PROPERTIES LABELS reliability TIMEOUT 600)
endif()
if(COMAC_TEST_SCOPE STREQUAL "all")
  add_test(NAME PretrainClasses COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reliability/pretrain_classes.sh
                                        $<TARGET_FILE:comac_cli> ${CMAKE_CURRENT_SOURCE_DIR}/reliability)
  set_tests_properties(PretrainClasses PROPERTIES LABELS reliability TIMEOUT 600)
endif()
# Settings checked whole before anything runs, through the binary: the typos of issue 33.
if(COMAC_TEST_SCOPE STREQUAL "all")
  add_test(NAME SettingsUpFront COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reliability/settings_up_front.sh $<TARGET_FILE:comac_cli>
                                        WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(SettingsUpFront PROPERTIES LABELS "reliability;cli" TIMEOUT 600)
endif()
# comac flops (the roofline's counter) through the binary.
if(COMAC_TEST_SCOPE STREQUAL "all")
  add_test(NAME FlopsCli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reliability/flops_cli.sh $<TARGET_FILE:comac_cli>
                         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(FlopsCli PROPERTIES LABELS "reliability;cli" TIMEOUT 600)
endif()
# comac table through outside engines (GNU parallel, a Slurm array's task bodies) against its
# own runner, kill and rerun, mixed commits refused; and --seeds against the run files.
if(COMAC_TEST_SCOPE STREQUAL "all")
  add_test(NAME TableEngines COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reliability/table_engines.sh $<TARGET_FILE:comac_cli>
                                     ${CMAKE_CURRENT_SOURCE_DIR}/reliability)
  add_test(NAME TableSeeds COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reliability/table_seeds.sh $<TARGET_FILE:comac_cli>
                                   ${CMAKE_CURRENT_SOURCE_DIR}/reliability)
  set_tests_properties(TableEngines TableSeeds PROPERTIES LABELS reliability TIMEOUT 600)
endif()
# comac table --slurm through a real single-node Slurm started by the test (skips, saying why,
# where the daemons cannot start); label slurm: run once, in the native phase.
if(COMAC_TEST_SCOPE STREQUAL "all")
  add_test(NAME TableSlurm COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reliability/table_slurm.sh $<TARGET_FILE:comac_cli>
                                   ${CMAKE_CURRENT_SOURCE_DIR}/reliability)
  set_tests_properties(TableSlurm PROPERTIES LABELS slurm TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()

# The documentation checks (tests/docs/docs_tests.cmake).
if(COMAC_TEST_SCOPE STREQUAL "all")
  include(${CMAKE_CURRENT_SOURCE_DIR}/docs/docs_tests.cmake)
endif()
