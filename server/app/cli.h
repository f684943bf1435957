// Small helpers shared by the subcommands: argument parsing with clear errors.
#pragma once

#include <climits>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace myolive::app {

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Parses `--name value` and `--flag` options plus positional arguments. `flags` lists the
// options that take no value; `options` those that take one. Anything else is a UsageError.
struct Args {
  std::vector<std::string> positional;
  std::map<std::string, std::string> values;

  Args(const std::vector<std::string>& argv, const std::vector<std::string>& options,
       const std::vector<std::string>& flags);
  bool has(const std::string& name) const { return values.count(name) != 0; }
  std::string get(const std::string& name, const std::string& fallback = "") const;
  // The option's value as a number: the whole text, finite, within [min, max]; the fallback
  // when absent. Anything else is a UsageError naming the option (exit 2).
  double number(const std::string& name, double fallback, double min = -HUGE_VAL, double max = HUGE_VAL) const;
  long long integer(const std::string& name, long long fallback, long long min = LLONG_MIN,
                    long long max = LLONG_MAX) const;
};

int RunModelInfo(const std::vector<std::string>& argv);
int RunSynth(const std::vector<std::string>& argv);
int RunInverseDynamics(const std::vector<std::string>& argv);
int RunProcess(const std::vector<std::string>& argv);
int RunCompare(const std::vector<std::string>& argv);
int RunImportOsim(const std::vector<std::string>& argv);
int RunUser(const std::vector<std::string>& argv);
int RunExport(const std::vector<std::string>& argv);
int RunBench(const std::vector<std::string>& argv);
int RunBenchPendulum(const std::vector<std::string>& argv);
// Mean and sample standard deviation of the finite values (NaN: none).
struct SampleStats {
  double mean = NAN, sd = NAN;
  int n = 0;
};
SampleStats MeanSd(const std::vector<double>& x);
int RunBenchBody(const std::vector<std::string>& argv);
int RunServe(const std::vector<std::string>& argv);
int RunNatNetEmulate(const std::vector<std::string>& argv);

}  // namespace myolive::app
