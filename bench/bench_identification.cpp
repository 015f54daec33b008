// Speed of `flexarm identify --modal` on the DaISy records (the goal: the robot arm's 4th-order
// modal fit in under a second): the whole job (PO-MOESP, the Ceres output-error fit with covariance,
// the split-record fits, validation), and its parts. Counters: validation FIT of output 1 and Ceres
// iterations, so the speed is read next to what it bought.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "flexarm/identification/modal_job.hpp"
#include "flexarm/io/csv.hpp"

namespace {

using namespace flexarm;

ModalJob robot_arm() {
  const auto f = std::filesystem::path(FLEXARM_SHARED_DATA_DIR) / "daisy_robot_arm" / "robot_arm.dat";
  ModalJob j;
  if (!std::filesystem::exists(f)) return j;
  const Mat d = read_whitespace_columns(f.string(), {"u", "y"});
  j.u = d.leftCols(1);
  j.y = d.rightCols(1);
  j.inputs = {"u"};
  j.outputs = {"y"};
  j.modes = 2;
  return j;
}

ModalJob cd_player(int modes) {
  const auto f = std::filesystem::path(FLEXARM_SHARED_DATA_DIR) / "daisy_cd_player_arm" / "CD_player_arm.csv";
  ModalJob j;
  if (!std::filesystem::exists(f)) return j;
  const Mat d = read_csv_columns(f.string(), {"u1", "u2", "y1", "y2"});
  j.u = d.leftCols(2);
  j.y = d.rightCols(2);
  j.inputs = {"u1", "u2"};
  j.outputs = {"y1", "y2"};
  j.modes = modes;
  return j;
}

void whole_job(benchmark::State& st, const ModalJob& job) {
  if (job.u.size() == 0) {
    st.SkipWithError("data not found");
    return;
  }
  ModalReport r;
  for (auto _ : st) r = run_modal_identification(job);
  st.counters["FIT_y1"] = r.fit_validation(0);
  st.counters["iterations"] = r.fit.iterations;
}

void subspace_only(benchmark::State& st, const ModalJob& job) {
  if (job.u.size() == 0) {
    st.SkipWithError("data not found");
    return;
  }
  const auto ne = job.u.rows() / 2;
  for (auto _ : st) benchmark::DoNotOptimize(po_moesp(job.u.topRows(ne), job.y.topRows(ne), 2 * job.modes, 20));
}

BENCHMARK_CAPTURE(whole_job, robot_arm_order4, robot_arm())->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(subspace_only, robot_arm_order4, robot_arm())->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(whole_job, cd_player_order4, cd_player(2))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(whole_job, cd_player_order8, cd_player(4))->Unit(benchmark::kMillisecond);

}  // namespace
