# Cross-compile for 32-bit ARM (armhf: Raspberry Pi OS 32-bit, older boards), ARMv7 + NEON.
# Uses crossbuild-essential-armhf and libopencv-{core,imgproc,video}-dev:armhf.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(KESTREL_TRIPLE arm-linux-gnueabihf)
set(CMAKE_C_FLAGS_INIT "-march=armv7-a -mfpu=neon-vfpv4 -mfloat-abi=hard")
set(CMAKE_CXX_FLAGS_INIT "-march=armv7-a -mfpu=neon-vfpv4 -mfloat-abi=hard")
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
