#include "granular/thread_policy.hpp"

#include <cctype>
#include <cstdlib>
#include <string>
#include <unistd.h>

namespace granular {

void reexec_with_spinning_threads(char** argv) {
    if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
    if (setenv("OMP_WAIT_POLICY", "ACTIVE", 1) != 0) return;
    execv("/proc/self/exe", argv);
}

bool threads_wait_passively() {
    const char* policy = std::getenv("OMP_WAIT_POLICY");
    if (policy == nullptr) return false;
    std::string upper(policy);
    for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return upper == "PASSIVE";
}

}  // namespace granular
