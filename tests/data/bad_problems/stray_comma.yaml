# a line starting with a comma before any content: yaml-cpp 0.7 LoadAll looped for ever on it
# (found by fuzz_learn_problem; tests/fuzz/README.md)
, checked against the CARE
name: stray_comma
