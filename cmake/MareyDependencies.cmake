# The one list of what marey's tiers need from the system. Every dependency is looked up
# here, once; each tier is built only when all of its dependencies were found, and the
# configure step says what it left out and why. The same names feed the pkg-config files
# (Requires.private / Libs.private) and the CMake package's find_dependency calls, so an
# installed marey never carries an absolute library path.
#
#   tier          needs (Debian package)
#   marey-core    libc, libm, pthread
#   marey-io      marey-core
#                 (JSON and XML are marey's own: src/io/json.c, src/io/xml.c)
#                 meshoptimizer (libmeshoptimizer-dev), optional
#                 libdraco (libdraco-dev, C++), optional (MAREY_DRACO)
#   marey-render  EGL, GLES 3 (libegl-dev, libgles-dev), libpng (libpng-dev),
#                 giflib (libgif-dev), libjpeg (libjpeg62-turbo-dev)   + marey-io
#                 libwebp (libwebp-dev), optional
#   marey-heat    CHOLMOD (libsuitesparse-dev)                         + marey-core
#   tests         cmocka (libcmocka-dev)
#   marey view    GLFW 3 (libglfw3-dev), optional; its tests: xvfb, xdotool

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)

set(MAREY_MISSING "")

# pkg-config modules: one variable prefix per dependency, an imported target for the build
# and the module name for the installed .pc files.
macro(marey_find_module prefix module)
  pkg_check_modules(${prefix} QUIET IMPORTED_TARGET ${module})
  if(${prefix}_FOUND)
    set(MAREY_HAVE_${prefix} ON)
  else()
    set(MAREY_HAVE_${prefix} OFF)
    list(APPEND MAREY_MISSING "${module}")
  endif()
endmacro()

marey_find_module(PNG libpng)
marey_find_module(GIF libgif)
marey_find_module(JPEG libjpeg)
marey_find_module(EGL egl)
marey_find_module(GLES glesv2)
marey_find_module(CMOCKA cmocka)
# The viewer (apps/viewer, `marey view`) only, never a library: GLFW 3 (libglfw3-dev).
# Optional: without it the viewer is left out and `marey view` says so.
marey_find_module(GLFW glfw3)

# CHOLMOD ships no pkg-config file on Debian 12: found by header and library name.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(CHOLMOD_LIBRARY cholmod)
if(CHOLMOD_INCLUDE_DIR AND CHOLMOD_LIBRARY)
  set(MAREY_HAVE_CHOLMOD ON)
  add_library(marey_dep_cholmod INTERFACE IMPORTED)
  set_target_properties(marey_dep_cholmod PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${CHOLMOD_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${CHOLMOD_LIBRARY}")
else()
  set(MAREY_HAVE_CHOLMOD OFF)
  list(APPEND MAREY_MISSING "cholmod")
endif()

# What each tier needs, as build targets, as pkg-config modules and as plain link names
# (the last two go into the installed .pc files and the CMake package).
set(MAREY_CORE_BUILD_DEPS Threads::Threads m)
set(MAREY_CORE_PC_REQUIRES "")
set(MAREY_CORE_PC_LIBS "-lpthread -lm")

set(MAREY_IO_BUILD_DEPS "")
set(MAREY_IO_PC_REQUIRES "")
set(MAREY_IO_PC_LIBS "")
# meshoptimizer (libmeshoptimizer-dev, a C++ library with a C API and a CMake package but
# no pkg-config file) decodes and encodes EXT_meshopt_compression. Optional, because the
# WebAssembly build has no Debian package to link: without it marey-io is still built,
# src/io/gltf_meshopt.c reports the extension unsupported, and its tests skip.
find_package(meshoptimizer CONFIG QUIET)
if(TARGET meshoptimizer::meshoptimizer)
  set(MAREY_HAVE_MESHOPT ON)
  add_library(marey_dep_meshopt INTERFACE IMPORTED)
  set_target_properties(marey_dep_meshopt PROPERTIES INTERFACE_COMPILE_DEFINITIONS MAREY_HAVE_MESHOPT
    INTERFACE_LINK_LIBRARIES meshoptimizer::meshoptimizer)
  list(APPEND MAREY_IO_BUILD_DEPS marey_dep_meshopt)
  set(MAREY_IO_PC_LIBS "-lmeshoptimizer")
else()
  set(MAREY_HAVE_MESHOPT OFF)
  list(APPEND MAREY_MISSING "meshoptimizer (EXT_meshopt_compression)")
endif()
# libdraco (libdraco-dev, C++) decodes KHR_draco_mesh_compression through the C shim
# src/io/gltf_draco.cpp, the one C++ source of the tiers. Optional (MAREY_DRACO, ON when
# found), for the same reason: without it the extension stays refused by name and its
# tests skip. Found through pkg-config, else by header and library name.
pkg_check_modules(DRACO QUIET IMPORTED_TARGET draco)
if(DRACO_FOUND)
  set(MAREY_DRACO_TARGET PkgConfig::DRACO)
else()
  find_path(DRACO_INCLUDE_DIR draco/compression/decode.h)
  find_library(DRACO_LIBRARY draco)
  if(DRACO_INCLUDE_DIR AND DRACO_LIBRARY)
    add_library(marey_dep_draco_lib INTERFACE IMPORTED)
    set_target_properties(marey_dep_draco_lib PROPERTIES INTERFACE_INCLUDE_DIRECTORIES
      "${DRACO_INCLUDE_DIR}" INTERFACE_LINK_LIBRARIES "${DRACO_LIBRARY}")
    set(MAREY_DRACO_TARGET marey_dep_draco_lib)
  endif()
endif()
if(MAREY_DRACO_TARGET)
  set(MAREY_DRACO_DEFAULT ON)
else()
  set(MAREY_DRACO_DEFAULT OFF)
endif()
option(MAREY_DRACO "Decode KHR_draco_mesh_compression through libdraco (C++)" ${MAREY_DRACO_DEFAULT})
if(MAREY_DRACO AND NOT MAREY_DRACO_TARGET)
  message(WARNING "MAREY_DRACO: libdraco (libdraco-dev) not found; KHR_draco_mesh_compression stays unsupported")
  set(MAREY_DRACO OFF CACHE BOOL "" FORCE)
endif()
if(MAREY_DRACO)
  enable_language(CXX)
  # The shim is C++ and libdraco's C++ runtime is libstdc++: C programs that link the
  # static tier need it named (the shared tier records it itself).
  add_library(marey_dep_draco INTERFACE IMPORTED)
  set_target_properties(marey_dep_draco PROPERTIES INTERFACE_COMPILE_DEFINITIONS MAREY_HAVE_DRACO
    INTERFACE_LINK_LIBRARIES "${MAREY_DRACO_TARGET};stdc++")
  list(APPEND MAREY_IO_BUILD_DEPS marey_dep_draco)
  string(APPEND MAREY_IO_PC_LIBS " -ldraco -lstdc++")
  string(STRIP "${MAREY_IO_PC_LIBS}" MAREY_IO_PC_LIBS)
  set(MAREY_IO_EXTRA_SOURCES ${PROJECT_SOURCE_DIR}/src/io/gltf_draco.cpp)
  # Under UBSan (MAREY_SANITIZE, MAREY_FUZZ) the shim is built without the vptr check:
  # it needs the C++ part of UBSan's runtime, which clang's C driver does not link into a
  # C program that links the static tier (fuzz targets, users), and the dynamic types it
  # would check are libdraco's own, which is not instrumented anyway.
  if(MAREY_SANITIZE OR MAREY_FUZZ)
    set_source_files_properties(${PROJECT_SOURCE_DIR}/src/io/gltf_draco.cpp PROPERTIES
      COMPILE_OPTIONS -fno-sanitize=vptr)
  endif()
elseif(NOT MAREY_DRACO_TARGET)
  list(APPEND MAREY_MISSING "draco (KHR_draco_mesh_compression)")
endif()
set(MAREY_IO_FOUND ON)

set(MAREY_RENDER_BUILD_DEPS PkgConfig::EGL PkgConfig::GLES PkgConfig::PNG PkgConfig::GIF
  PkgConfig::JPEG)
set(MAREY_RENDER_PC_REQUIRES "egl glesv2 libpng libgif libjpeg")
set(MAREY_RENDER_PC_LIBS "")
# libwebp (libwebp-dev) decodes EXT_texture_webp images; optional like the other codecs
# the WebAssembly build lacks: without it WebP textures are refused as unsupported.
pkg_check_modules(WEBP QUIET IMPORTED_TARGET libwebp)
if(WEBP_FOUND)
  set(MAREY_HAVE_WEBP ON)
  add_library(marey_dep_webp INTERFACE IMPORTED)
  set_target_properties(marey_dep_webp PROPERTIES INTERFACE_COMPILE_DEFINITIONS MAREY_HAVE_WEBP
    INTERFACE_LINK_LIBRARIES PkgConfig::WEBP)
  list(APPEND MAREY_RENDER_BUILD_DEPS marey_dep_webp)
  # The glTF loader (marey-io) prefers an EXT_texture_webp image over the core fallback
  # only when marey-render, built beside it, can decode it: it is told so, nothing linked.
  add_library(marey_dep_webp_flag INTERFACE IMPORTED)
  set_target_properties(marey_dep_webp_flag PROPERTIES INTERFACE_COMPILE_DEFINITIONS MAREY_HAVE_WEBP)
  list(APPEND MAREY_IO_BUILD_DEPS marey_dep_webp_flag)
  string(APPEND MAREY_RENDER_PC_REQUIRES " libwebp")
else()
  set(MAREY_HAVE_WEBP OFF)
  list(APPEND MAREY_MISSING "libwebp (EXT_texture_webp)")
endif()
set(MAREY_RENDER_FOUND ${MAREY_IO_FOUND})
foreach(d EGL GLES PNG GIF JPEG)
  if(NOT MAREY_HAVE_${d})
    set(MAREY_RENDER_FOUND OFF)
  endif()
endforeach()

set(MAREY_HEAT_BUILD_DEPS marey_dep_cholmod)
set(MAREY_HEAT_PC_REQUIRES "")
set(MAREY_HEAT_PC_LIBS "-lcholmod")
set(MAREY_HEAT_FOUND ${MAREY_HAVE_CHOLMOD})
