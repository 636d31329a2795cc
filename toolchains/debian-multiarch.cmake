# Shared part of the Debian multiarch toolchains. Expects KESTREL_TRIPLE.
# Debian multiarch keeps target libraries in /usr/lib/<triple> and arch-independent headers
# (Eigen, Catch2, OpenCV's headers) in /usr/include, so the sysroot is the host's /usr with
# CMAKE_LIBRARY_ARCHITECTURE selecting the target's library folder.
set(CMAKE_C_COMPILER ${KESTREL_TRIPLE}-gcc-12)
set(CMAKE_CXX_COMPILER ${KESTREL_TRIPLE}-g++-12)
find_program(_kestrel_cc ${CMAKE_C_COMPILER})
if(NOT _kestrel_cc)
  set(CMAKE_C_COMPILER ${KESTREL_TRIPLE}-gcc)
  set(CMAKE_CXX_COMPILER ${KESTREL_TRIPLE}-g++)
endif()
set(CMAKE_LIBRARY_ARCHITECTURE ${KESTREL_TRIPLE})
set(CMAKE_FIND_ROOT_PATH /usr/${KESTREL_TRIPLE} /)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
# Run target binaries (unit tests, generators) under qemu-user with the multiarch loader.
# The loader must come from the same glibc build as the libc.so.6 it loads: the target's
# libraries (libc6:<arch>, OpenCV) live in /usr/lib/<triple> and their loader is the multiarch
# /lib/ld-linux-*.so, which qemu finds by the binary's interpreter path without -L. The cross
# toolchain's older copy in /usr/<triple>/lib (libc6-<arch>-cross), picked by -L /usr/<triple>,
# does not match that libc.so.6: its _rtld_global layout differs, and every pthread_create
# (OpenCV's TBB workers) walks a corrupt stack-cache list.
find_program(KESTREL_QEMU NAMES qemu-${CMAKE_SYSTEM_PROCESSOR}-static qemu-${CMAKE_SYSTEM_PROCESSOR})
if(KESTREL_QEMU)
  if(EXISTS /usr/lib/${KESTREL_TRIPLE}/libc.so.6 OR EXISTS /lib/${KESTREL_TRIPLE}/libc.so.6)
    set(CMAKE_CROSSCOMPILING_EMULATOR ${KESTREL_QEMU})
  else()
    set(CMAKE_CROSSCOMPILING_EMULATOR ${KESTREL_QEMU} -L /usr/${KESTREL_TRIPLE})
  endif()
endif()
