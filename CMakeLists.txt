# Kestrel: onboard target tracking and following for a multirotor companion computer.
# Layers (bottom to top): rtos_shim -> algo / hal -> app. The layer rules are enforced by
# kestrel_add_module() in cmake/Layers.cmake: a target may only link what its layer allows.
cmake_minimum_required(VERSION 3.25)
project(kestrel VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(KESTREL_BUILD_TESTS "Build unit tests" ON)
option(KESTREL_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(KESTREL_STACK_USAGE "Emit -fstack-usage files for the static-memory audit" ON)
option(KESTREL_FUZZ "Build libFuzzer targets (clang only)" OFF)
set(KESTREL_STACK_LIMIT 65536 CACHE STRING "Largest allowed stack frame of a project function, bytes")


# --- third-party (Debian 12 packages) -----------------------------------------------
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# Debian 12 ships OpenCV's CMake package only in the full libopencv-dev meta package; the
# per-module -dev packages Kestrel needs (core, imgproc, video) carry headers and libraries
# only. kestrel_find_opencv_module() makes the imported targets opencv_<module> from those,
# for the host and for a multiarch cross build alike.
find_path(KESTREL_OPENCV_INCLUDE opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
function(kestrel_find_opencv_module mod required)
  if(TARGET opencv_${mod})
    return()
  endif()
  # The runtime soname as a fallback: libopencv-video406 brings calib3d406 (the oracle) without its -dev.
  find_library(KESTREL_OPENCV_${mod}_LIB NAMES opencv_${mod} libopencv_${mod}.so.406)
  if(NOT KESTREL_OPENCV_${mod}_LIB)
    if(required)
      message(FATAL_ERROR "OpenCV module '${mod}' not found: apt-get install libopencv-${mod}-dev "
                          "(for a cross build: libopencv-${mod}-dev:<arch>)")
    endif()
    return()
  endif()
  add_library(opencv_${mod} SHARED IMPORTED GLOBAL)
  set_target_properties(opencv_${mod} PROPERTIES IMPORTED_LOCATION ${KESTREL_OPENCV_${mod}_LIB})
  target_include_directories(opencv_${mod} SYSTEM INTERFACE ${KESTREL_OPENCV_INCLUDE})
endfunction()
foreach(m core imgproc video)
  kestrel_find_opencv_module(${m} TRUE)
endforeach()
target_link_libraries(opencv_imgproc INTERFACE opencv_core)
target_link_libraries(opencv_video INTERFACE opencv_imgproc opencv_core)
# calib3d is only a reference oracle for tests and benchmarks; never linked by firmware.
kestrel_find_opencv_module(calib3d FALSE)
set(KESTREL_HAVE_CALIB3D OFF)
if(TARGET opencv_calib3d)
  set(KESTREL_HAVE_CALIB3D ON)
  target_link_libraries(opencv_calib3d INTERFACE opencv_imgproc opencv_core)
endif()
message(STATUS "OpenCV headers ${KESTREL_OPENCV_INCLUDE}; calib3d oracle: ${KESTREL_HAVE_CALIB3D}")

# --- project-wide flags (our code only; third-party headers are SYSTEM) --------------
# No fused multiply-add contraction: GCC contracts a*b+c into one rounding on aarch64 and armhf
# (and on x86 with FMA), so the board would compute other floats than the x86 build the tests and
# the simulator run. Without it the same inputs give the same bytes on every target: a flight
# log from the board replays bit for bit on a laptop.
add_compile_options(-ffp-contract=off)
set(KESTREL_WARNINGS -Wall -Wextra -Werror -Wnon-virtual-dtor -Wno-psabi)
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # `#pragma omp simd` is a hint: clang warns when it cannot vectorize a loop (the fuzz build).
  list(APPEND KESTREL_WARNINGS -Wno-pass-failed)
endif()
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^arm" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 for 32-bit ARM misreads Eigen's fixed-size sign vectors in its own headers as
  # "maybe uninitialized" (Eigen/src/Core/BooleanRedux.h); x86-64 and aarch64 keep the check.
  list(APPEND KESTREL_WARNINGS -Wno-maybe-uninitialized)
endif()
if(KESTREL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(KESTREL_SANITIZE=1)
  # GCC 12's flow warnings misfire on sanitizer-instrumented code (libstdc++ std::function
  # "maybe uninitialized", memset bounds in std::fill/vector): the release build keeps them as errors.
  list(APPEND KESTREL_WARNINGS -Wno-maybe-uninitialized -Wno-stringop-overflow -Wno-array-bounds)
endif()
if(KESTREL_STACK_USAGE AND NOT KESTREL_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-fstack-usage)
endif()
# Eigen must never allocate on the heap in the loop; tests assert this with
# Eigen::internal::set_is_malloc_allowed(false) (see tests/support/alloc_guard.h).
add_compile_definitions(EIGEN_RUNTIME_NO_MALLOC)
# Eigen places temporaries of dynamic-size kernels (used inside its fixed-size decompositions) on
# the stack with alloca up to this many bytes and on the heap beyond it; the memory audit accepts
# Eigen's "dynamic" frames as bounded by this limit, and the allocation guard catches the heap.
add_compile_definitions(EIGEN_STACK_ALLOCATION_LIMIT=16384)

# --- layer rules ---------------------------------------------------------------------
# Every project library is made by kestrel_add_module(<name> LAYER <layer> ...). The name
# carries the layer (kestrel_rt_*, kestrel_algo_*, kestrel_hal_*, kestrel_app_*) and the
# function refuses, at configure time, any dependency its layer may not use:
#   rt    -> nothing of ours (std only, Threads)
#   algo  -> kestrel_rt_containers (header-only), other algo modules, Eigen, OpenCV core/imgproc/video
#   hal   -> kestrel_rt_*, other hal modules; a module declared SIM may also use algo
#            modules and OpenCV core/imgproc (the simulator's renderer and camera geometry)
#   app   -> everything of ours, Eigen, OpenCV core/imgproc/video
# Tests and benchmarks (kestrel_add_test / LAYER bench) may also link opencv_calib3d as an oracle.
set(KESTREL_FIRMWARE_OPENCV opencv_core opencv_imgproc opencv_video)

function(_kestrel_check_dep layer sim dep owner)
  if(dep MATCHES "^(PUBLIC|PRIVATE|INTERFACE)$")
    return()
  endif()
  set(ok FALSE)
  if(dep STREQUAL "Threads::Threads" OR dep STREQUAL "rt" OR dep STREQUAL "dl")
    set(ok TRUE)
  elseif(layer STREQUAL "rt")
    if(dep MATCHES "^kestrel_rt_")
      set(ok TRUE)
    endif()
  elseif(layer STREQUAL "algo")
    if(dep STREQUAL "kestrel_rt_containers" OR dep MATCHES "^kestrel_algo_" OR dep STREQUAL "Eigen3::Eigen"
       OR dep IN_LIST KESTREL_FIRMWARE_OPENCV)
      set(ok TRUE)
    endif()
  elseif(layer STREQUAL "hal")
    if(dep MATCHES "^kestrel_(rt|hal)_")
      set(ok TRUE)
    elseif(sim AND (dep MATCHES "^kestrel_algo_" OR dep STREQUAL "Eigen3::Eigen"
                    OR dep STREQUAL "opencv_core" OR dep STREQUAL "opencv_imgproc"))
      set(ok TRUE)
    endif()
  elseif(layer STREQUAL "app")
    if(dep MATCHES "^kestrel_" OR dep STREQUAL "Eigen3::Eigen" OR dep IN_LIST KESTREL_FIRMWARE_OPENCV)
      set(ok TRUE)
    endif()
  elseif(layer STREQUAL "bench" OR layer STREQUAL "test")
    set(ok TRUE)
  endif()
  if(NOT ok)
    message(FATAL_ERROR "layer rule: ${owner} (layer '${layer}') may not link '${dep}'. "
                        "See the layer table in the top-level CMakeLists.txt.")
  endif()
endfunction()

# kestrel_add_module(<name> LAYER <rt|algo|hal|app> [SIM] [INTERFACE] SOURCES ... DEPS ...)
function(kestrel_add_module name)
  cmake_parse_arguments(M "SIM;INTERFACE" "LAYER" "SOURCES;DEPS" ${ARGN})
  if(NOT name MATCHES "^kestrel_${M_LAYER}_")
    message(FATAL_ERROR "module ${name}: a ${M_LAYER} module must be named kestrel_${M_LAYER}_<what>")
  endif()
  foreach(d IN LISTS M_DEPS)
    _kestrel_check_dep(${M_LAYER} "${M_SIM}" ${d} ${name})
  endforeach()
  if(M_INTERFACE)
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${PROJECT_SOURCE_DIR})
    if(M_DEPS)
      target_link_libraries(${name} INTERFACE ${M_DEPS})
    endif()
  else()
    add_library(${name} STATIC ${M_SOURCES})
    target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
    if(M_DEPS)
      target_link_libraries(${name} PUBLIC ${M_DEPS})
    endif()
    kestrel_target_flags(${name} ${M_LAYER})
  endif()
  set_property(GLOBAL APPEND PROPERTY KESTREL_LIBS_${M_LAYER} ${name})
endfunction()

# Warnings as errors on our code; algo is also built without exceptions and RTTI.
function(kestrel_target_flags tgt layer)
  target_compile_options(${tgt} PRIVATE ${KESTREL_WARNINGS})
  if(layer STREQUAL "algo")
    target_compile_options(${tgt} PRIVATE -fno-exceptions -fno-rtti)
  endif()
endfunction()

# kestrel_add_firmware(<exe> SOURCES ... DEPS ...): an executable that ships to the board.
# It is listed for the OpenCV-module and memory audits (tests/audit/).
function(kestrel_add_firmware name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS" ${ARGN})
  foreach(d IN LISTS M_DEPS)
    _kestrel_check_dep(app FALSE ${d} ${name})
  endforeach()
  add_executable(${name} ${M_SOURCES})
  target_link_libraries(${name} PRIVATE ${M_DEPS})
  target_link_options(${name} PRIVATE -Wl,--as-needed)
  kestrel_target_flags(${name} app)
  set_property(GLOBAL APPEND PROPERTY KESTREL_FIRMWARE_EXES ${name})
endfunction()

# Include every subfolder of <dir> that has a CMakeLists.txt (one module per folder),
# so adding a module never edits a shared file.
macro(kestrel_add_subfolders)
  file(GLOB _kestrel_children LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
  list(SORT _kestrel_children)
  foreach(_c IN LISTS _kestrel_children)
    if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${_c} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_c}/CMakeLists.txt)
      add_subdirectory(${_c})
    endif()
  endforeach()
endmacro()

enable_testing()
if(KESTREL_BUILD_TESTS)
  find_package(Catch2 2.13 REQUIRED)
endif()

add_subdirectory(rtos_shim)
add_subdirectory(algo)
add_subdirectory(hal)
add_subdirectory(app)
include(packaging/Packaging.cmake)  # CPack DEB: the `package` target
if(KESTREL_BUILD_TESTS)
  add_subdirectory(tests)          # includes tests/fuzz when KESTREL_FUZZ is ON
elseif(KESTREL_FUZZ AND EXISTS ${PROJECT_SOURCE_DIR}/tests/fuzz/CMakeLists.txt)
  add_subdirectory(tests/fuzz)     # host-fuzz preset: fuzz targets only, no Catch2 needed
endif()
