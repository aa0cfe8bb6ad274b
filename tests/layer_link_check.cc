// Linked with one layer's whole library and only the dependencies that its target declares
// (tests/CMakeLists.txt): that it links at all is the check.
#include <cstdio>

int main() {
  std::printf("%s links with its declared dependencies alone: 1 passed, 0 failed\n",
              GROUNDCAL_LAYER);
  return 0;
}
