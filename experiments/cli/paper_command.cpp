#include <iostream>

#include "shakearray/experiments/cli/commands.hpp"
#include "shakearray/experiments/output/figures.hpp"
#include "shakearray/experiments/paper/paper.hpp"
#include "shakearray/experiments/paper/paper_report.hpp"

namespace shakearray::app {

int run_paper(const CommandLine& cl) {
  const Config config = load_config(cl);
  check_output_target(cl.out);                               // before minutes of computing
  if (cl.plots) prepare_figures();                           // Python loads while the paper computes
  const paper::Paper result = paper::compute_paper(config);  // bad input fails before any output exists
  StagedOutput out(cl.out);
  paper::write_paper(result, resolved_config_json(config), out, cl.plots);
  out.commit();
  std::cout << "paper: Figures 3-8, 10-20, the baselines, the fit-built FFC, the online demonstrations and the drive "
               "iteration -> "
            << (out.target() / "report.md").string() << "\n";
  return 0;
}

}  // namespace shakearray::app
