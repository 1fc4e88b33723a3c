// Minimal reader for the text fixtures under tests/fixtures: lines "<key> <numbers...>", blocks
// started by "case <name> <ints...>", '#' comments.
#pragma once

#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace mcpc::test {

struct FixtureCase {
  std::string name;
  std::vector<int> dims;
  std::map<std::string, std::vector<double>> values;
  const std::vector<double>& at(const std::string& key) const {
    auto it = values.find(key);
    if (it == values.end()) throw std::runtime_error("fixture " + name + ": no key " + key);
    return it->second;
  }
};

inline std::vector<FixtureCase> read_fixture(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open fixture " + path);
  std::vector<FixtureCase> cases;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream is(line);
    std::string key;
    is >> key;
    if (key == "case") {
      FixtureCase c;
      is >> c.name;
      int d;
      while (is >> d)
        c.dims.push_back(d);
      cases.push_back(c);
      continue;
    }
    if (cases.empty()) throw std::runtime_error("fixture " + path + ": data before first case");
    std::vector<double> v;
    double x;
    while (is >> x)
      v.push_back(x);
    cases.back().values[key] = v;
  }
  return cases;
}

}  // namespace mcpc::test
