name: stray_comma
# a line starting with a comma: yaml-cpp 0.7 LoadAll looped for ever on it (found by fuzz_learn_problem)
, checked against the CARE
plant: {}
