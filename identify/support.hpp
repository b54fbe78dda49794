#pragma once
// Pieces the three fits share (support.cpp): the measured FRFs in the band, their
// weights, the comparison of measured and model, and the warnings of an outcome.

#include <complex>
#include <functional>
#include <string>
#include <vector>

#include "shakearray/identify/identify.hpp"

namespace shakearray::identify {

/// H1 from the input to each output, the bins inside the band only.
struct MeasuredFrf {
  std::vector<double> f_hz;
  std::vector<std::vector<std::complex<double>>> h;  // [output][bin]
  std::vector<std::vector<double>> coherence, sigma;  // sigma: relative std of H1, per bin
  int segments = 0;
};

/// Throws LabDataError when the record is too short for one segment, or the band holds
/// fewer than 4 bins.
[[nodiscard]] MeasuredFrf measured_frf(const LabRecord& rec, const FitCommon& c);

/// The record's input and outputs, checked: present, of an allowed role, excited over the
/// band ("why" names the fit for the messages).
struct Signals {
  const LabChannel* input = nullptr;
  std::vector<const LabChannel*> outputs;
};
[[nodiscard]] Signals select_signals(const LabRecord& rec, const FitCommon& c, const std::vector<Role>& input_roles,
                                     const std::vector<Role>& output_roles, const std::string& why);

/// Fills result.outputs from the time-domain simulation `yhat` ([output][sample]) and the
/// model FRF `h_model(output, f_hz)`.
void compare(const Signals& s, const MeasuredFrf* frf, const std::vector<std::vector<double>>& yhat,
             const std::function<std::complex<double>(std::size_t, double)>& h_model, FitResult* result);

/// Copies the outcome and adds its warnings (not converged, not identifiable, a poor fit,
/// residuals that are not white).
void finish(const SolveOutcome& outcome, FitResult* result);

/// The common fields of a result.
[[nodiscard]] FitResult begin_result(const std::string& kind, const LabRecord& rec, const FitCommon& c);

}  // namespace shakearray::identify
