// RVO2 2.0.3 timed on the two cases of `rigkit bench crowd`, single thread, by the thread's CPU
// time. Written for rigkit; links RVO2 built from its own sources by build.sh (nothing of RVO2
// is in the project).
//
//   harness circle N   RVO2's circle (radius 200 m per 250 agents), its first steps (sparse)
//   harness jam N      N agents on a 3.2 m lattice in a disc, each to its antipode (dense)
//
// Parameters as RVO2's circle example: setAgentDefaults(15, 10, 10, 10, 1.5, 2), time step
// 0.25 s, preferred velocity toward the goal, clamped to 1 m/s. Prints one line:
// "rvo2 CASE N: RATE agent-steps/s (thread CPU, median of 5 samples)".
#include <RVO.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <vector>

static double cpu_seconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

static void steer(RVO::RVOSimulator &sim, const std::vector<RVO::Vector2> &goals) {
  for (std::size_t i = 0; i < sim.getNumAgents(); ++i) {
    RVO::Vector2 to_goal = goals[i] - sim.getAgentPosition(i);
    if (RVO::absSq(to_goal) > 1.0f) to_goal = RVO::normalize(to_goal);
    sim.setAgentPrefVelocity(i, to_goal);
  }
}

// Median agent-steps/s of `samples` samples of `steps` steps after `warm` steps.
static double rate(RVO::RVOSimulator &sim, const std::vector<RVO::Vector2> &goals, int warm,
                   int steps, int samples) {
  for (int k = 0; k < warm; ++k) {
    steer(sim, goals);
    sim.doStep();
  }
  std::vector<double> rates;
  for (int s = 0; s < samples; ++s) {
    double t = cpu_seconds();
    for (int k = 0; k < steps; ++k) {
      steer(sim, goals);
      sim.doStep();
    }
    rates.push_back(double(sim.getNumAgents()) * steps / (cpu_seconds() - t));
  }
  std::sort(rates.begin(), rates.end());
  return rates[rates.size() / 2];
}

int main(int argc, char **argv) {
  if (argc != 3 || (std::strcmp(argv[1], "circle") != 0 && std::strcmp(argv[1], "jam") != 0)) {
    std::fprintf(stderr, "usage: %s circle|jam AGENTS\n", argv[0]);
    return 2;
  }
  const bool jam = std::strcmp(argv[1], "jam") == 0;
  const int n = std::atoi(argv[2]);
  if (n < 1) {
    std::fprintf(stderr, "AGENTS must be a positive integer, got '%s'\n", argv[2]);
    return 2;
  }
  RVO::RVOSimulator sim;
  sim.setTimeStep(0.25f);
  sim.setAgentDefaults(15.0f, 10, 10.0f, 10.0f, 1.5f, 2.0f);
  std::vector<RVO::Vector2> starts;
  if (jam) {
    // rigkit's jam scenario: lattice cells nearest the centre first (ties by x, then y).
    const float spacing = 3.2f;
    const float disc = std::sqrt(n / 3.14159265f) * spacing;
    const int side = int(std::ceil(2.0f * disc / spacing)) + 2;
    for (int i = -side; i <= side; ++i)
      for (int j = -side; j <= side; ++j) starts.push_back(RVO::Vector2(i * spacing, j * spacing));
    std::sort(starts.begin(), starts.end(), [](const RVO::Vector2 &a, const RVO::Vector2 &b) {
      const float la = RVO::absSq(a), lb = RVO::absSq(b);
      if (la != lb) return la < lb;
      if (a.x() != b.x()) return a.x() < b.x();
      return a.y() < b.y();
    });
    starts.resize(n);
  } else {
    const float ring = std::max(200.0f * n / 250.0f, 5.0f);
    for (int i = 0; i < n; ++i) {
      const float a = i * 6.28318531f / n;
      starts.push_back(RVO::Vector2(ring * std::cos(a), ring * std::sin(a)));
    }
  }
  std::vector<RVO::Vector2> goals;
  for (const RVO::Vector2 &p : starts) {
    sim.addAgent(p);
    goals.push_back(-p);
  }
  // The same windows as `rigkit bench crowd`: the jam after 40 steps, the circle's first steps.
  const double r = jam ? rate(sim, goals, 40, 20, 5)
                       : rate(sim, goals, 2, int(std::min(200L, std::max(2L, 2000000L / n))), 5);
  std::printf("rvo2 %s %d: %.6e agent-steps/s (thread CPU, median of 5 samples)\n", argv[1], n, r);
  return 0;
}
