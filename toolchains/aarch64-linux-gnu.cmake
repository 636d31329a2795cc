# Cross-compile for 64-bit ARM Linux boards (Raspberry Pi 4/5 with a 64-bit OS, Jetson, RK3588).
# Uses Debian's cross compiler (crossbuild-essential-arm64) and multiarch libraries
# (libopencv-{core,imgproc,video}-dev:arm64, installed under /usr/lib/aarch64-linux-gnu).
# Tests run under qemu-user via CMAKE_CROSSCOMPILING_EMULATOR.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(KESTREL_TRIPLE aarch64-linux-gnu)
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
