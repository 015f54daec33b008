# cmake -DTARGETS=<flexarmTargets.cmake> -P link_closure.cmake
#
# The link closure of every exported target (INTERFACE_LINK_LIBRARIES followed transitively, $<LINK_ONLY:>
# and build-interface wrappers stripped) against the tree of docs/ARCHITECTURE.md: the numerical areas
# reach no YAML or JSON library, and a simulation reaches no controller, learner, Riccati solver or Ipopt.
cmake_minimum_required(VERSION 3.25)
if(NOT EXISTS "${TARGETS}")
  message(FATAL_ERROR "no export file ${TARGETS}")
endif()
file(READ "${TARGETS}" text)
string(REPLACE ";" "<semicolon>" text "${text}")  # the matches below must stay one list item each
string(REGEX MATCHALL "set_target_properties\\(flexarm::[a-z_]+ PROPERTIES[^)]*\\)" blocks "${text}")
set(names "")
foreach(b IN LISTS blocks)
  string(REGEX MATCH "flexarm::([a-z_]+)" _ "${b}")
  set(t ${CMAKE_MATCH_1})
  list(APPEND names ${t})
  set(deps "")
  if(b MATCHES "INTERFACE_LINK_LIBRARIES \"([^\"]*)\"")
    string(REGEX REPLACE "\\$<LINK_ONLY:([^>]*)>" "\\1" deps "${CMAKE_MATCH_1}")
    string(REPLACE "\\" "" deps "${deps}")
    string(REPLACE "<semicolon>" ";" deps "${deps}")
  endif()
  set(direct_${t} "${deps}")
endforeach()
if(NOT names)
  message(FATAL_ERROR "${TARGETS}: no flexarm:: target found")
endif()

function(closure t out)
  set(seen "")
  set(todo ${direct_${t}})
  while(todo)
    list(POP_FRONT todo d)
    if(d STREQUAL "" OR d IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${d})
    if(d MATCHES "^flexarm::([a-z_]+)$")
      list(APPEND todo ${direct_${CMAKE_MATCH_1}})
    endif()
  endwhile()
  set(${out} "${seen}" PARENT_SCOPE)
endfunction()

# target | what its closure must not contain (regular expressions)
set(rules
  "core|yaml|nlohmann|flexarm::model"
  "model|yaml|nlohmann|flexarm::simulation|flexarm::tuning|IPOPT|ceres|NLOPT|SUNDIALS"
  "analysis|yaml|nlohmann|flexarm::model"
  "riccati|yaml|nlohmann|flexarm::learning|flexarm::model"
  "learning|yaml|nlohmann|flexarm::control|flexarm::simulation|flexarm::model"
  "simulation|yaml|nlohmann|flexarm::control|flexarm::learning|flexarm::riccati|IPOPT|flexarm::lapack"
  "control|yaml|nlohmann|flexarm::io$|flexarm::schema"
  "identification|yaml|nlohmann|flexarm::io$|flexarm::schema|flexarm::simulation|IPOPT"
  "tuning|yaml|nlohmann|flexarm::io$|flexarm::model"
  "io|flexarm::model|flexarm::schema|IPOPT|ceres|NLOPT")
set(failures "")
foreach(rule IN LISTS rules)
  string(REPLACE "|" ";" parts "${rule}")
  list(POP_FRONT parts t)
  if(NOT t IN_LIST names)
    string(APPEND failures "\n  flexarm::${t} is not exported")
    continue()
  endif()
  closure(${t} reach)
  foreach(forbidden IN LISTS parts)
    foreach(d IN LISTS reach)
      if(d MATCHES "${forbidden}")
        string(APPEND failures "\n  flexarm::${t} reaches ${d} (forbidden: ${forbidden})")
      endif()
    endforeach()
  endforeach()
  message(STATUS "flexarm::${t}: ${reach}")
endforeach()
if(failures)
  message(FATAL_ERROR "link closure against docs/ARCHITECTURE.md's tree:${failures}")
endif()
