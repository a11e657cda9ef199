// qpOASES on the benchmark's QPs: qpoases_solve DIR (built and run by run.sh).
//
// Reads DIR/qp_CASE.txt for every case of DIR/cases.txt (written by `cargo run --release -p
// mpcgen-bench --bin peers`) and flies
// each closed loop as qpOASES is meant to be used in MPC: `init` on a loop's first QP, then
// `hotstart` from the previous active set (options `setToMPC`). Each call is timed with a
// steady clock, best of three rounds per QP. Writes DIR/qpoases_CASE.txt: per QP the time in
// microseconds and the first input (NaN where qpOASES reports failure).

#include <qpOASES.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

USING_NAMESPACE_QPOASES

namespace {

const int kRounds = 3;

// Numbers as the exporter writes them, `inf` and `-inf` included (which `>>` does not read).
std::vector<double> read_values(std::ifstream& in, std::size_t count) {
  std::vector<double> v(count);
  std::string token;
  for (double& x : v) {
    in >> token;
    x = std::strtod(token.c_str(), nullptr);
  }
  return v;
}

// qpOASES's infinity is a large finite number.
double clip(double x) { return std::fmax(-INFTY, std::fmin(INFTY, x)); }

}  // namespace

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : "bench/peers/out";
  std::ifstream list(dir + "/cases.txt");
  std::string entry;
  while (std::getline(list, entry)) {
    const std::string case_name = entry.substr(0, entry.find('\t'));
    const std::string name = dir + "/qp_" + case_name + ".txt";
    std::ifstream in(name);
    if (!in) {
      std::cerr << name << ": cannot read the file\n";
      return 1;
    }
    std::size_t n, m, qps, nu, identity, steps;
    in >> n >> m >> qps >> nu >> identity >> steps;
    // With the input rows of C the identity they are qpOASES's simple bounds.
    const std::size_t bounds = identity ? n : 0, rows = m - bounds;
    std::vector<double> h = read_values(in, n * n), c = read_values(in, m * n);
    for (double& x : h) x *= 2.0;  // qpOASES minimises x'Hx/2 + g'x
    std::vector<double> a(c.begin() + bounds * n, c.end());
    std::vector<std::vector<double>> q(qps), lb(qps), ub(qps), lba(qps), uba(qps), offset(qps);
    for (std::size_t k = 0; k < qps; ++k) {
      q[k] = read_values(in, n);
      std::vector<double> lo = read_values(in, m), hi = read_values(in, m);
      offset[k] = read_values(in, nu);  // u_0 = (C V)_(0..nu) + offset
      read_values(in, nu);              // the exact first input, compared by compare.py
      for (std::size_t i = 0; i < m; ++i) {
        (i < bounds ? lb[k] : lba[k]).push_back(clip(lo[i]));
        (i < bounds ? ub[k] : uba[k]).push_back(clip(hi[i]));
      }
    }
    std::vector<double> best(qps, std::numeric_limits<double>::infinity());
    std::vector<std::vector<double>> first(qps, std::vector<double>(nu));
    for (int round = 0; round < kRounds; ++round) {
      for (std::size_t start = 0; start < qps; start += steps) {
        QProblem solver(static_cast<int_t>(n), static_cast<int_t>(rows));
        Options options;
        options.setToMPC();
        options.printLevel = PL_NONE;
        solver.setOptions(options);
        for (std::size_t k = start; k < start + steps && k < qps; ++k) {
          int_t working_set_recalculations = 1000;
          double* lbk = bounds ? lb[k].data() : nullptr;
          double* ubk = bounds ? ub[k].data() : nullptr;
          const auto t0 = std::chrono::steady_clock::now();
          const returnValue status =
              k == start ? solver.init(h.data(), q[k].data(), a.data(), lbk, ubk, lba[k].data(),
                                       uba[k].data(), working_set_recalculations)
                         : solver.hotstart(q[k].data(), lbk, ubk, lba[k].data(), uba[k].data(),
                                           working_set_recalculations);
          const auto t1 = std::chrono::steady_clock::now();
          best[k] = std::fmin(best[k], std::chrono::duration<double, std::micro>(t1 - t0).count());
          std::vector<double> x(n);
          solver.getPrimalSolution(x.data());
          for (std::size_t i = 0; i < nu; ++i) {
            double u = offset[k][i];
            for (std::size_t j = 0; j < n; ++j) u += c[i * n + j] * x[j];
            first[k][i] = status == SUCCESSFUL_RETURN ? u : std::nan("");
          }
        }
      }
    }
    std::ofstream out(dir + "/qpoases_" + case_name + ".txt");
    out.precision(17);
    for (std::size_t k = 0; k < qps; ++k) {
      out << best[k];
      for (double u : first[k]) out << ' ' << u;
      out << '\n';
    }
    std::cerr << "qpOASES, " << case_name << ": " << qps << " QPs\n";
  }
  return 0;
}
