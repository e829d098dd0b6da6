# The WebAssembly build (`make web`): emcmake cmake -S . -B build-web, from the top-level
# CMakeLists.txt when EMSCRIPTEN is set. It builds one executable, marey_web, written as
# build-web/marey.js + build-web/marey.wasm (a factory createMarey(), -sMODULARIZE), from
# marey-core and the parts of marey-io that need no system library, plus the bindings in
# web/*.c. Left out (see docs/web.md): threads (no -pthread: marey_skin_pool_create and the
# weights solvers' threads fall back or fail as on a one-core machine), EGL, CHOLMOD
# (marey-heat), libpng/libjpeg/giflib (images stay encoded bytes; the page decodes them),
# ffmpeg (MP4), and the x86 SIMD kernels. URDF is in: its XML reader is marey's own.

set(MAREY_WEB_WARNINGS -Wall -Wextra -Wshadow -Wno-unused-parameter)
if(MAREY_WERROR)
  list(APPEND MAREY_WEB_WARNINGS -Werror)
endif()

# ---- the sources of marey_web: the one place to add to ------------------------------------
# MAREY_WEB_LIB_FOLDERS: src/ folders whose .c files go into the library part (an archive,
# so only what the bindings reach is linked). MAREY_WEB_LIB_EXCLUDE: files of those folders
# left out (regular expressions on the path). MAREY_WEB_SOURCES: files linked into the
# executable as they are (bindings, the page's C code, the renderer sources); append to it,
# e.g. list(APPEND MAREY_WEB_SOURCES ${PROJECT_SOURCE_DIR}/web/viewer_web.c).
set(MAREY_WEB_LIB_FOLDERS core math anim kin deform io)
set(MAREY_WEB_LIB_EXCLUDE
  "_(avx2|avx512)\\.c$"          # x86 kernels: the scalar references run instead
)
set(MAREY_WEB_SOURCES
  ${PROJECT_SOURCE_DIR}/web/marey_web.c
  ${PROJECT_SOURCE_DIR}/web/marey_load_web.c
  ${PROJECT_SOURCE_DIR}/web/marey_robot_web.c
)
# Functions the page calls through the module besides the EMSCRIPTEN_KEEPALIVE ones.
set(MAREY_WEB_EXPORTS _malloc _free)
# ---- end of the source list ------------------------------------------------------------------

# The viewer page (web/index.html, web/viewer.js, web/viewer_web.c, which loads files) and
# the renderer it draws with, in WebGL 2 through Emscripten's HTML5 API
# (src/render/gl_context_web.c in place of EGL; no image decoder: the page decodes images).
if("io" IN_LIST MAREY_WEB_LIB_FOLDERS)
  include(${PROJECT_SOURCE_DIR}/cmake/MareyShaders.cmake)
  marey_generate_shaders(${PROJECT_BINARY_DIR}/generated/marey_shaders.c)
  foreach(f render.c view.c skin_gpu.c gl_context.c gl_context_web.c)
    list(APPEND MAREY_WEB_SOURCES ${PROJECT_SOURCE_DIR}/src/render/${f})
  endforeach()
  list(APPEND MAREY_WEB_SOURCES ${PROJECT_SOURCE_DIR}/web/viewer_web.c
    ${PROJECT_BINARY_DIR}/generated/marey_shaders.c)
  foreach(f index.html viewer.js)
    add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/${f}
      COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/web/${f} ${PROJECT_BINARY_DIR}/${f}
      DEPENDS ${PROJECT_SOURCE_DIR}/web/${f})
  endforeach()
  add_custom_target(marey_web_page ALL DEPENDS ${PROJECT_BINARY_DIR}/index.html ${PROJECT_BINARY_DIR}/viewer.js)
endif()

set(MAREY_WEB_LIB_SOURCES "")
foreach(f ${MAREY_WEB_LIB_FOLDERS})
  file(GLOB s CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${f}/*.c)
  list(APPEND MAREY_WEB_LIB_SOURCES ${s})
endforeach()
foreach(x ${MAREY_WEB_LIB_EXCLUDE})
  list(FILTER MAREY_WEB_LIB_SOURCES EXCLUDE REGEX "${x}")
endforeach()

file(GLOB MAREY_WEB_SRC_DIRS LIST_DIRECTORIES true ${PROJECT_SOURCE_DIR}/src/*)
list(FILTER MAREY_WEB_SRC_DIRS EXCLUDE REGEX "\\.[ch]$")

add_library(marey_web_lib STATIC ${MAREY_WEB_LIB_SOURCES})
target_include_directories(marey_web_lib PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${MAREY_WEB_SRC_DIRS})
target_compile_options(marey_web_lib PRIVATE ${MAREY_WEB_WARNINGS})
target_compile_definitions(marey_web_lib PRIVATE MAREY_NO_SIMD)

add_executable(marey_web ${MAREY_WEB_SOURCES})
target_include_directories(marey_web PRIVATE ${PROJECT_SOURCE_DIR}/web ${MAREY_WEB_SRC_DIRS})
target_compile_options(marey_web PRIVATE ${MAREY_WEB_WARNINGS})
target_link_libraries(marey_web PRIVATE marey_web_lib)
list(JOIN MAREY_WEB_EXPORTS "," MAREY_WEB_EXPORT_LIST)
target_link_options(marey_web PRIVATE
  -sMODULARIZE=1 -sEXPORT_NAME=createMarey
  -sALLOW_MEMORY_GROWTH=1
  -sFULL_ES3=1 -sUSE_WEBGL2=1
  -sEXPORTED_FUNCTIONS=${MAREY_WEB_EXPORT_LIST}
  -sEXPORTED_RUNTIME_METHODS=UTF8ToString,stringToUTF8,lengthBytesUTF8,FS
)
set_target_properties(marey_web PROPERTIES OUTPUT_NAME marey SUFFIX .js
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# The JavaScript API beside the module, so build-web/ is a folder a page can be served from.
add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/marey_api.js
  COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/web/marey_api.js ${PROJECT_BINARY_DIR}/marey_api.js
  DEPENDS ${PROJECT_SOURCE_DIR}/web/marey_api.js)
add_custom_target(marey_web_api ALL DEPENDS ${PROJECT_BINARY_DIR}/marey_api.js)

# ---- marey-bench's sampling and skinning cases in wasm (not built by default) --------------
# `make web-bench` builds build-web/marey-bench.js (run by Node) and runs
# bench/web/bench.mjs, which sets its figures beside the native marey-bench's.
file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/generated/marey_bench_cases.inc
  CONTENT "MAREY_BENCH(sample)\nMAREY_BENCH(skin)\n")
add_executable(marey_web_bench EXCLUDE_FROM_ALL ${PROJECT_SOURCE_DIR}/bench/main.c
  ${PROJECT_SOURCE_DIR}/bench/common.c ${PROJECT_SOURCE_DIR}/bench/bench_sample.c
  ${PROJECT_SOURCE_DIR}/bench/bench_skin.c)
target_include_directories(marey_web_bench PRIVATE ${PROJECT_SOURCE_DIR}/bench
  ${PROJECT_BINARY_DIR}/generated ${MAREY_WEB_SRC_DIRS})
target_compile_options(marey_web_bench PRIVATE ${MAREY_WEB_WARNINGS})
target_link_libraries(marey_web_bench PRIVATE marey_web_lib)
target_link_options(marey_web_bench PRIVATE -sALLOW_MEMORY_GROWTH=1 -sENVIRONMENT=node -sEXIT_RUNTIME=1
  -sSINGLE_FILE=1) # the wasm inside the .js: emscripten 3.1.6 would fetch() a path under Node 18+
set_target_properties(marey_web_bench PROPERTIES OUTPUT_NAME marey-bench SUFFIX .js
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
