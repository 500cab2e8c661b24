# Sanitizer and fuzzer builds (README "Sanitizers and fuzzers").
#
# HULLTRACK_SANITIZE: a -fsanitize= list applied to every target of the build, e.g.
#   "address,undefined" (ASan + UBSan, LeakSanitizer included) or "thread" (TSan).
#   Every report is fatal: -fno-sanitize-recover=all, and the run-time options below
#   halt on the first error. Tests run with HULLTRACK_SANITIZER_ENV (ctest sets it),
#   which points the run-times at the committed suppressions in tests/sanitizers/:
#   those hold reports from uninstrumented third-party code only (Mesa lavapipe, the
#   Vulkan loader), never from hulltrack's own.
# HULLTRACK_BUILD_FUZZERS: the libFuzzer targets of tests/fuzz (clang only). The library
#   is instrumented with -fsanitize=fuzzer-no-link,address,undefined; the fuzzers link
#   with -fsanitize=fuzzer. Libraries the parsers use (OpenCV, nlohmann json, toml++) are
#   linked uninstrumented. Keep this in its own build directory: tests and benches are
#   off there.
set(HULLTRACK_SANITIZE "" CACHE STRING
    "Sanitizers for every target (-fsanitize= list: address,undefined or thread)")
option(HULLTRACK_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz (clang)" OFF)

if(HULLTRACK_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HULLTRACK_BUILD_FUZZERS needs clang (-DCMAKE_CXX_COMPILER=clang++-14), "
                        "not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  if(HULLTRACK_SANITIZE AND NOT HULLTRACK_SANITIZE STREQUAL "address,undefined")
    message(FATAL_ERROR "HULLTRACK_BUILD_FUZZERS uses address,undefined; "
                        "HULLTRACK_SANITIZE=${HULLTRACK_SANITIZE} does not fit it")
  endif()
  set(HULLTRACK_SANITIZE "address,undefined")
  set(HULLTRACK_BUILD_TESTS OFF)
  set(HULLTRACK_BUILD_BENCH OFF)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

set(HULLTRACK_SANITIZER_ENV "")
if(HULLTRACK_SANITIZE)
  if(HULLTRACK_SANITIZE MATCHES "thread" AND HULLTRACK_SANITIZE MATCHES "address")
    message(FATAL_ERROR "HULLTRACK_SANITIZE: thread and address cannot be combined")
  endif()
  add_compile_options(-fsanitize=${HULLTRACK_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  if(NOT HULLTRACK_BUILD_FUZZERS)
    # -O1 and line tables, whatever the build type: the suite runs fast enough under the
    # sanitizers, the build is quicker than at -O2/-O3, and reports name file and line.
    add_compile_options(-O1 -g1)
  else()
    add_compile_options(-g)
  endif()
  add_link_options(-fsanitize=${HULLTRACK_SANITIZE} -fno-sanitize-recover=all)
  set(supp "${PROJECT_SOURCE_DIR}/tests/sanitizers")
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang" AND HULLTRACK_SANITIZE MATCHES "undefined")
    add_compile_options(-fsanitize-ignorelist=${supp}/ubsan-ignorelist.txt)
  endif()
  # UBSan: a stack per report; fatal anyway through -fno-sanitize-recover.
  list(APPEND HULLTRACK_SANITIZER_ENV
       "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:suppressions=${supp}/ubsan.supp")
  if(HULLTRACK_SANITIZE MATCHES "address")
    # ASan + LeakSanitizer: a leak in hulltrack fails the test; lsan.supp names the
    # third-party allocations that live until exit.
    # OpenCV's gPhoto2 video backend probes USB for cameras on every path handed to
    # cv::VideoCapture and leaks libusb's device list from a plugin it unloads again,
    # so no suppression can name it: the backend, which reads no file, is turned off.
    list(APPEND HULLTRACK_SANITIZER_ENV "OPENCV_VIDEOIO_PRIORITY_GPHOTO2=0")
    # The Vulkan loader unloads lavapipe and the layers when the instance goes; what they
    # still hold is then reported as leaked from an "unknown module", which no suppression
    # can name. Preloaded, they stay mapped (and their allocations reachable).
    set(preload "")
    foreach(lib vulkan_lvp VkLayer_khronos_validation VkLayer_MESA_device_select)
      find_library(HULLTRACK_PRELOAD_${lib} ${lib})
      if(HULLTRACK_PRELOAD_${lib})
        string(APPEND preload " ${HULLTRACK_PRELOAD_${lib}}")
      endif()
    endforeach()
    string(STRIP "${preload}" preload)
    if(preload)
      list(APPEND HULLTRACK_SANITIZER_ENV "LD_PRELOAD=${preload}")
    endif()
    list(APPEND HULLTRACK_SANITIZER_ENV
         "ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:verify_asan_link_order=0:check_initialization_order=1:strict_init_order=1:detect_stack_use_after_return=1"
         "LSAN_OPTIONS=suppressions=${supp}/lsan.supp:print_suppressions=0")
  endif()
  if(HULLTRACK_SANITIZE MATCHES "thread")
    list(APPEND HULLTRACK_SANITIZER_ENV
         "TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions=${supp}/tsan.supp")
  endif()
endif()
