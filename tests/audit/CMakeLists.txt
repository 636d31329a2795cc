# Audits, run by ctest after the full build (label "audit"):
#   audit_memory         static-memory audit of this build (stack frames, heap symbols in algo, sizes)
#   audit_selftest       proves the memory audit fails on an injected allocation / oversized frame
#   audit_opencv_modules firmware uses OpenCV core/imgproc/video only (no calib3d symbol anywhere)
# `cmake --build <dir> --target memory_audit` runs the memory audit on its own.
set(KESTREL_AUDIT_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "")
string(REGEX REPLACE "nm$" "size" KESTREL_SIZE "${CMAKE_NM}")
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND KESTREL_STACK_USAGE AND NOT KESTREL_SANITIZE)
  add_custom_target(memory_audit
    COMMAND NM=${CMAKE_NM} SIZE=${KESTREL_SIZE} bash ${CMAKE_CURRENT_SOURCE_DIR}/memory_audit.sh ${PROJECT_BINARY_DIR}
            --stack-limit ${KESTREL_STACK_LIMIT}
    USES_TERMINAL)
  add_test(NAME audit_memory COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/memory_audit.sh ${PROJECT_BINARY_DIR}
           --stack-limit ${KESTREL_STACK_LIMIT} --nm ${CMAKE_NM} --size ${KESTREL_SIZE})
  add_test(NAME audit_selftest COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/audit_selftest.sh ${CMAKE_CXX_COMPILER}
           ${CMAKE_CURRENT_SOURCE_DIR}/memory_audit.sh)
  set_tests_properties(audit_memory audit_selftest PROPERTIES LABELS audit)
  if(NOT CMAKE_CROSSCOMPILING)
    set_tests_properties(audit_selftest PROPERTIES ENVIRONMENT "NM=${CMAKE_NM}")
  endif()
endif()

get_filename_component(_cv_libdir ${KESTREL_OPENCV_core_LIB} DIRECTORY)
set(KESTREL_OPENCV_LIBDIR ${_cv_libdir} CACHE INTERNAL "")
function(_kestrel_opencv_audit)
  get_property(_exes GLOBAL PROPERTY KESTREL_FIRMWARE_EXES)
  set(_files)
  foreach(e IN LISTS _exes)
    list(APPEND _files $<TARGET_FILE:${e}>)
  endforeach()
  foreach(layer rt algo hal app)
    get_property(_l GLOBAL PROPERTY KESTREL_LIBS_${layer})
    foreach(l IN LISTS _l)
      get_target_property(_type ${l} TYPE)
      if(NOT _type STREQUAL "INTERFACE_LIBRARY")
        list(APPEND _files $<TARGET_FILE:${l}>)
      endif()
    endforeach()
  endforeach()
  add_test(NAME audit_opencv_modules COMMAND ${CMAKE_COMMAND} -E env NM=${CMAKE_NM} READELF=${CMAKE_READELF}
           bash ${KESTREL_AUDIT_DIR}/opencv_audit.sh ${KESTREL_OPENCV_LIBDIR} ${_files})
  set_tests_properties(audit_opencv_modules PROPERTIES LABELS audit)
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL _kestrel_opencv_audit)
