
# ../shared beside the checkout holds the reference data; tests that need it skip with a
# message when it is absent.
get_filename_component(MAREY_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)

function(marey_add_test_dir dir prefix)
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/test_*.c)
  foreach(src ${tests})
    get_filename_component(name ${src} NAME_WE)
    string(REGEX REPLACE "^test_" "" short ${name})
    set(exe ${prefix}_${short})
    add_executable(${exe} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/test_common.c)
    target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${MAREY_SRC_DIRS})
    target_compile_options(${exe} PRIVATE ${MAREY_WARNINGS})
    target_compile_definitions(${exe} PRIVATE MAREY_SHARED_DIR="${MAREY_SHARED_DIR}"
      MAREY_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MAREY_BINARY_DIR="${PROJECT_BINARY_DIR}")
    target_link_libraries(${exe} PRIVATE marey_demo marey_umbrella_static PkgConfig::CMOCKA)
    # A C++ companion (test_NAME.cpp: libdraco's encoder, for the Draco tests) is built in
    # when libdraco is (MAREY_DRACO); without it those tests skip.
    if(MAREY_DRACO AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/${name}.cpp)
      target_sources(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/${name}.cpp)
      target_compile_options(${exe} PRIVATE ${MAREY_WARNINGS})
      target_link_libraries(${exe} PRIVATE ${MAREY_DRACO_TARGET})
      target_compile_definitions(${exe} PRIVATE MAREYT_HAVE_DRACO_ENCODER)
    endif()
    add_test(NAME ${prefix}.${short} COMMAND ${exe})
    set_tests_properties(${prefix}.${short} PROPERTIES ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout"
      SKIP_RETURN_CODE 77)
  endforeach()
endfunction()

# Tests mirror the modules: tests/<module>/test_*.c becomes the ctest case <module>.<name>.
foreach(module core math anim kin deform io render demo ref)
  marey_add_test_dir(${module} ${module})
endforeach()

# Every public header compiles on its own, as C and as C++.
set(header_srcs "")
foreach(h ${MAREY_HEADERS})
  get_filename_component(hn ${h} NAME_WE)
  file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/headers/c_${hn}.c
    CONTENT "#include \"marey/${hn}.h\"\nint marey_header_c_${hn}(void) { return 0; }\n")
  file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/headers/cxx_${hn}.cpp
    CONTENT "#include \"marey/${hn}.h\"\nint marey_header_cxx_${hn}() { return 0; }\n")
  list(APPEND header_srcs ${CMAKE_CURRENT_BINARY_DIR}/headers/c_${hn}.c
    ${CMAKE_CURRENT_BINARY_DIR}/headers/cxx_${hn}.cpp)
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/headers/main.c
  CONTENT "#include <stdio.h>\nint main(void) { puts(\"every public header compiles alone as C and C++\"); return 0; }\n")
add_executable(headers_standalone ${header_srcs} ${CMAKE_CURRENT_BINARY_DIR}/headers/main.c)
target_include_directories(headers_standalone PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_compile_options(headers_standalone PRIVATE $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra -Werror -std=c11 -pedantic>
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Werror>)
target_link_libraries(headers_standalone PRIVATE m)
add_test(NAME headers.standalone COMMAND headers_standalone)

# Command-line tests: shell scripts run with the built binary.
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_*.sh)
foreach(t ${cli_tests})
  get_filename_component(name ${t} NAME_WE)
  string(REGEX REPLACE "^test_" "" short ${name})
  add_test(NAME cli.${short} COMMAND bash ${t} $<TARGET_FILE:marey> ${MAREY_SHARED_DIR})
  set_tests_properties(cli.${short} PROPERTIES SKIP_RETURN_CODE 77
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endforeach()

# The installed package works for a program that uses it (not under the sanitizers or
# fuzzing, whose flags an outside program would need too).
add_test(NAME install.core_headers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/test_core_headers.sh
  ${PROJECT_BINARY_DIR})
if(NOT MAREY_SANITIZE AND NOT MAREY_FUZZ)
  add_test(NAME install.consumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.sh
    ${PROJECT_BINARY_DIR} ${CMAKE_C_COMPILER})
endif()

# The Python package: installed into a virtual environment in the build folder from the
# static tiers, then its pytest suite (python/tests) against the command-line tool. Under
# the sanitizers the extension is built with them too and the interpreter preloads their
# runtime.
if(TARGET marey AND TARGET marey_io_static AND NOT MAREY_FUZZ)
  add_test(NAME python.pytest COMMAND bash ${PROJECT_SOURCE_DIR}/python/tests/run_ctest.sh
    ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} $<TARGET_FILE:marey> ${MAREY_SHARED_DIR}
    $<BOOL:${MAREY_SANITIZE}> ${CMAKE_C_COMPILER})
  set_tests_properties(python.pytest PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()

# Fuzz targets: tests/fuzz/fuzz_NAME.c defines LLVMFuzzerTestOneInput. Outside a fuzzing
# build each is linked with a plain main (tests/fuzz/replay_main.c) as replay_NAME, and the
# test fuzz.NAME replays its committed corpus and the ../shared/findings inputs made for
# it: the inputs that once broke marey stay regression tests under every build, the
# sanitizers' included.
if(NOT MAREY_FUZZ)
  file(GLOB fuzzers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_*.c)
  foreach(src ${fuzzers})
    get_filename_component(name ${src} NAME_WE)
    string(REGEX REPLACE "^fuzz_" "" short ${name})
    add_executable(replay_${short} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/replay_main.c)
    target_compile_options(replay_${short} PRIVATE ${MAREY_WARNINGS})
    target_include_directories(replay_${short} PRIVATE ${MAREY_SRC_DIRS})
    target_link_libraries(replay_${short} PRIVATE marey_umbrella_static)
    add_test(NAME fuzz.${short} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/replay.sh
      $<TARGET_FILE:replay_${short}> ${short} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${short}
      ${MAREY_SHARED_DIR})
    set_tests_properties(fuzz.${short} PROPERTIES SKIP_RETURN_CODE 77)
  endforeach()
endif()
if(MAREY_FUZZ)
  file(GLOB fuzzers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_*.c)
  foreach(src ${fuzzers})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    # fuzz_json_parse and fuzz_xml reach the JSON and XML readers' internal headers
    # (src/io/json.h, src/io/xml.h).
    target_include_directories(${name} PRIVATE ${MAREY_SRC_DIRS})
    target_link_libraries(${name} PRIVATE marey_umbrella_static)
  endforeach()
endif()
