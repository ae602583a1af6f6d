// Replays the sims vectors (hardware/vectors/*.csv) through the C++ controllers.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "controllers.hpp"
#include "test_util.hpp"

using namespace cl;

namespace {

struct Vector {
  std::string name;
  int controller = -1;
  uint32_t dt_us = 0;
  double rtol = 0, atol = 0;
  std::vector<double> params;
  size_t n_log = 0;
  std::vector<std::vector<double>> rows;  // y, r, u, log...
};

std::vector<double> split_doubles(const std::string& s, char sep) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep))
    if (!item.empty()) out.push_back(std::strtod(item.c_str(), nullptr));
  return out;
}

bool load(const std::string& path, Vector& v) {
  std::ifstream in(path);
  if (!in) return false;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      size_t eq = line.find('=');
      if (eq == std::string::npos) continue;
      std::string key = line.substr(2, eq - 2), value = line.substr(eq + 1);
      if (key == "name") v.name = value;
      else if (key == "controller") v.controller = std::atoi(value.c_str());
      else if (key == "dt_us") v.dt_us = uint32_t(std::atol(value.c_str()));
      else if (key == "rtol") v.rtol = std::strtod(value.c_str(), nullptr);
      else if (key == "atol") v.atol = std::strtod(value.c_str(), nullptr);
      else if (key == "params") v.params = split_doubles(value, ' ');
      else if (key == "n_log") v.n_log = size_t(std::atoi(value.c_str()));
    } else if (std::isalpha(static_cast<unsigned char>(line[0]))) {
      continue;  // column names
    } else {
      v.rows.push_back(split_doubles(line, ','));
    }
  }
  return v.controller >= 0 && !v.params.empty() && !v.rows.empty();
}

}  // namespace

int test_vectors(const std::vector<std::string>& files) {
  int n_files = 0;
  for (const std::string& path : files) {
    Vector v;
    if (!load(path, v)) {
      CHECK(!"unreadable vector file");
      std::printf("  %s\n", path.c_str());
      continue;
    }
    ++n_files;
    Validation val = validate_controller(uint8_t(v.controller), v.dt_us, v.params.data(),
                                         v.params.size());
    CHECK(val.ok());
    if (!val.ok()) {
      std::printf("  %s: params refused, reason %d index %d\n", v.name.c_str(),
                  int(val.reason), int(val.detail));
      continue;
    }
    Controller c;
    c.configure(uint8_t(v.controller), v.dt_us, v.params.data(), v.params.size(), false, 0,
                0);
    const double dt = double(v.dt_us) / 1e6;
    double max_err = 0.0, max_rel = 0.0;
    size_t bad = 0, first_bad = 0;
    for (size_t k = 0; k < v.rows.size(); ++k) {
      const std::vector<double>& row = v.rows[k];
      if (row.size() != 3 + v.n_log) { ++bad; continue; }
      double u = c.step(row[0], row[1], double(k) * dt);
      auto compare = [&](double got, double want) {
        double err = std::fabs(got - want);
        if (got == want) err = 0.0;  // equal infinities
        max_err = std::fmax(max_err, err);
        if (want != 0.0) max_rel = std::fmax(max_rel, err / std::fabs(want));
        if (!(err <= v.rtol * std::fabs(want) + v.atol) && got != want) {
          if (bad++ == 0) first_bad = k;
        }
      };
      compare(u, row[2]);
      for (size_t j = 0; j < v.n_log; ++j) compare(c.log()[j], row[3 + j]);
    }
    CHECK_EQ(bad, size_t(0));
    std::printf("vector %-26s %5zu samples  max|err| %.3g  max rel %.3g  %s", v.name.c_str(),
                v.rows.size(), max_err, max_rel, bad ? "FAIL" : "ok");
    if (bad) std::printf(" (%zu mismatches, first at sample %zu)", bad, first_bad);
    std::printf("\n");
  }
  return n_files;
}
