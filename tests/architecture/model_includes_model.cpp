// Compiled with only the model area's include roots (tests/CMakeLists.txt): must compile.
#include "flexarm/model/arm_model.hpp"
int main() { return 0; }
