// Compiled with only the model area's include roots (tests/CMakeLists.txt): must NOT compile, since
// model does not link tuning (docs/ARCHITECTURE.md). If it does, the include roots enforce nothing.
#include "flexarm/model/arm_model.hpp"
#include "flexarm/tuning/optimizer.hpp"
int main() { return 0; }
