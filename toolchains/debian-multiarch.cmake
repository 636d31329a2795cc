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
find_program(KESTREL_QEMU NAMES qemu-${CMAKE_SYSTEM_PROCESSOR}-static qemu-${CMAKE_SYSTEM_PROCESSOR})
if(KESTREL_QEMU)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${KESTREL_QEMU} -L /usr/${KESTREL_TRIPLE})
endif()
