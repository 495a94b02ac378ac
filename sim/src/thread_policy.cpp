#include "granular/thread_policy.hpp"

#include <cstdlib>
#include <unistd.h>

namespace granular {

void reexec_with_spinning_threads(char** argv) {
    if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
    if (setenv("OMP_WAIT_POLICY", "ACTIVE", 1) != 0) return;
    execv("/proc/self/exe", argv);
}

}  // namespace granular
