# flexarm_area(<name> SOURCES ... [PUBLIC deps...] [PRIVATE deps...]
#              [PRIVATE_HEADERS src-relative...] [SHARED_HEADERS src-relative...])
#
# One static library per area: target flexarm_<name>, alias flexarm::<name>, exported as flexarm::<name>.
# The dependency graph of docs/ARCHITECTURE.md is enforced by the compiler: each target sees its own
# public headers through an include root that holds only include/flexarm/<name>/ (a symbolic link), and
# a dependency's headers only because it links that dependency. An include of an area it does not link
# is "No such file or directory". PRIVATE_HEADERS (src/<dir>/x.hpp) are visible to this target alone;
# SHARED_HEADERS to the targets of this project that link it (the internal adapters), and never installed.
# Quoted includes are written "flexarm/<area>/x.hpp" or "<dir>/x.hpp"; a bare "x.hpp" or a "../" include
# (found next to the including file, past the include roots) stops the configuration.
set(FLEXARM_INCLUDE_ROOTS ${PROJECT_BINARY_DIR}/include-roots)

function(_flexarm_link_header root relative)
  get_filename_component(dir ${root}/${relative} DIRECTORY)
  file(MAKE_DIRECTORY ${dir})
  if(NOT EXISTS ${root}/${relative})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${relative} ${root}/${relative} SYMBOLIC)
  endif()
endfunction()

function(_flexarm_check_includes file)
  file(STRINGS ${file} lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
  foreach(line IN LISTS lines)
    string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*\"([^\"]*)\".*" "\\1" inc "${line}")
    if(NOT inc MATCHES "^[a-z_]+/" OR inc MATCHES "\\.\\.")
      message(FATAL_ERROR "${file}: #include \"${inc}\" bypasses the include roots of cmake/flexarm_area.cmake; "
                          "write \"flexarm/<area>/...\" or \"<dir>/...\"")
    endif()
  endforeach()
endfunction()

function(flexarm_area name)
  cmake_parse_arguments(PARSE_ARGV 1 A "" "" "SOURCES;PUBLIC;PRIVATE;PRIVATE_HEADERS;SHARED_HEADERS")
  set(t flexarm_${name})
  list(TRANSFORM A_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/src/ OUTPUT_VARIABLE sources)
  add_library(${t} STATIC ${sources})
  add_library(flexarm::${name} ALIAS ${t})
  set_target_properties(${t} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  if(EXISTS ${PROJECT_SOURCE_DIR}/include/flexarm/${name})
    set(root ${FLEXARM_INCLUDE_ROOTS}/public/${name})
    _flexarm_link_header(${root} include/flexarm/${name})
    # The link is include/flexarm/<name> inside the root: strip the "include/" level.
    target_include_directories(${t} PUBLIC $<BUILD_INTERFACE:${root}/include> $<INSTALL_INTERFACE:include>)
    file(GLOB headers ${PROJECT_SOURCE_DIR}/include/flexarm/${name}/*.hpp)
    list(APPEND sources ${headers})
  endif()
  foreach(kind PRIVATE SHARED)
    if(A_${kind}_HEADERS)
      string(TOLOWER ${kind} k)
      set(root ${FLEXARM_INCLUDE_ROOTS}/${k}/${name})
      foreach(h IN LISTS A_${kind}_HEADERS)
        _flexarm_link_header(${root} src/${h})
        list(APPEND sources ${PROJECT_SOURCE_DIR}/src/${h})
      endforeach()
      if(kind STREQUAL "PRIVATE")
        target_include_directories(${t} PRIVATE ${root}/src)
      else()
        target_include_directories(${t} PUBLIC $<BUILD_INTERFACE:${root}/src>)
      endif()
    endif()
  endforeach()
  foreach(f IN LISTS sources)
    _flexarm_check_includes(${f})
  endforeach()
  target_link_libraries(${t} PUBLIC ${A_PUBLIC} PRIVATE ${A_PRIVATE} $<BUILD_INTERFACE:flexarm_options>)
  set_property(GLOBAL APPEND PROPERTY FLEXARM_AREAS ${t})
endfunction()
