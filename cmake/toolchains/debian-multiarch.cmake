# Shared by the toolchain files here: Debian's <triple>-gcc/g++ and its multiarch layout
# (libraries in /usr/lib/<triple>, target headers in /usr/include/<triple>, the C library's
# runtime in /usr/<triple>). The including file sets COMAC_TARGET_TRIPLE and COMAC_EMULATOR.
set(CMAKE_C_COMPILER ${COMAC_TARGET_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${COMAC_TARGET_TRIPLE}-g++)
set(CMAKE_LIBRARY_ARCHITECTURE ${COMAC_TARGET_TRIPLE})
# Search the target's multiarch directories (and /usr for the architecture-independent Eigen
# headers and config); programs come from the host.
set(CMAKE_FIND_ROOT_PATH /usr/${COMAC_TARGET_TRIPLE} /usr)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
# Never pick up an x86 library of the host's (e.g. Embree or CHOLMOD without a :<arch> package).
set(CMAKE_IGNORE_PATH /usr/lib/x86_64-linux-gnu /lib/x86_64-linux-gnu /usr/lib/x86_64-linux-gnu/cmake)
# Test binaries run under qemu-user with the target's loader and libraries (qemu's -L). The
# guest's LD_LIBRARY_PATH puts the cross toolchain's C library first: without it the loader
# comes from /usr/<triple> (libc6-<arch>-cross) but libc.so.6 from /usr/lib/<triple> (libc6:<arch>,
# pulled in by the -dev:<arch> packages), two builds of glibc whose private interfaces differ:
# a second thread then hangs in a futex (aarch64) or crashes (armhf).
# COMAC_EMULATED tells the tests they run emulated (tests/support/test_support.h: the few whose
# oracle is slow under qemu run a smaller configuration there, each saying which).
# OMP_WAIT_POLICY is set so that the test main does not re-exec itself for it (an exec of
# /proc/self/exe under qemu-user would run qemu, not the test).
find_program(COMAC_QEMU ${COMAC_EMULATOR})
if(COMAC_QEMU)
  set(CMAKE_CROSSCOMPILING_EMULATOR env;COMAC_EMULATED=1;OMP_WAIT_POLICY=PASSIVE;${COMAC_QEMU};-L;/usr/${COMAC_TARGET_TRIPLE};-E;LD_LIBRARY_PATH=/usr/${COMAC_TARGET_TRIPLE}/lib)
endif()
