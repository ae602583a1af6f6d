#include <cstdio>

#include "test_util.hpp"

int main(int argc, char** argv) {
  std::vector<std::string> files(argv + 1, argv + argc);
  test_framing();
  test_device();
  test_sensors();
  int n_vectors = test_vectors(files);
  std::printf("%d checks, %d failures, %d vector files\n", t::checks(), t::failures(),
              n_vectors);
  if (n_vectors == 0) {
    std::printf("FAIL: no vector files given\n");
    return 1;
  }
  return t::failures() == 0 ? 0 : 1;
}
