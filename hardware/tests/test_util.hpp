// Minimal test harness for the host build (no external framework).
#pragma once

#include <cstdio>
#include <string>
#include <vector>

namespace t {

inline int& failures() { static int n = 0; return n; }
inline int& checks() { static int n = 0; return n; }

inline void check(bool ok, const char* expr, const char* file, int line) {
  ++checks();
  if (!ok) {
    ++failures();
    std::printf("FAIL %s:%d: %s\n", file, line, expr);
  }
}

}  // namespace t

#define CHECK(x) ::t::check(static_cast<bool>(x), #x, __FILE__, __LINE__)
#define CHECK_EQ(a, b) ::t::check((a) == (b), #a " == " #b, __FILE__, __LINE__)

void test_framing();
void test_device();
void test_sensors();
int test_vectors(const std::vector<std::string>& files);
