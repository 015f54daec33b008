// Uses the installed flexarm as any other project would: a problem file read by flexarm::io, the arm
// linearised, its CARE solved and certified, a short closed-loop run. Exit 0 only if every step is ok.
#include <cstdio>

#include "flexarm/schema/problem.hpp"
#include "flexarm/schema/problem_setup.hpp"
#include "flexarm/io/versions.hpp"
#include "flexarm/model/arm_dynamics.hpp"
#include "flexarm/riccati/riccati.hpp"
#include "flexarm/simulation/simulator.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer PROBLEM.yaml\n");
    return 2;
  }
  const flexarm::Problem problem = flexarm::load_problem(argv[1]);
  const flexarm::ArmModel model(problem.plant);
  const int nq = model.nq();
  const flexarm::Linearization lin = flexarm::linearize(model, model.nominal_inertia(), flexarm::Vec::Zero(nq),
                                                        flexarm::Vec::Zero(nq), flexarm::Vec2::Zero());
  flexarm::RiccatiProblem care;
  care.A = lin.A;
  care.B = lin.Bu;
  care.Q = flexarm::Mat::Identity(2 * nq, 2 * nq);
  care.R = flexarm::Mat::Identity(2, 2);
  const flexarm::RiccatiResult ric = flexarm::solve_riccati(care);

  flexarm::SimulationSetup setup = flexarm::simulation_setup(problem, model);
  setup.options.t_end = 1.0;
  auto controller = flexarm::make_controller("ct_pid", problem, model);
  const flexarm::SimulationResult sim = flexarm::simulate(model, setup, *controller);

  std::printf("flexarm %s: CARE n=%d %s (residual %.2e), ct_pid 1 s %s, %zu libraries\n",
              flexarm::library_versions().at("flexarm").c_str(), 2 * nq, flexarm::to_string(ric.status),
              ric.residual_rel, sim.ok() ? "ok" : sim.message.c_str(), flexarm::library_versions().size());
  return ric.ok() && ric.stabilizing && sim.ok() && sim.t_reached >= 1.0 - 1e-9 ? 0 : 1;
}
