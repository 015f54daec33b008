# Per-target settings, never global flags.
add_library(flexarm_options INTERFACE)
target_compile_features(flexarm_options INTERFACE cxx_std_20)
target_compile_options(flexarm_options INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion>)
if(FLEXARM_SANITIZE)
  target_compile_options(flexarm_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(flexarm_options INTERFACE -fsanitize=address,undefined)
endif()
