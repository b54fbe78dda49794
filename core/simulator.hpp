#pragma once
// The time view: the digital TVC loop at the controller rate fs, with the plant of
// plant.hpp integrated between samples. One parameter set (ModelParams) with the
// frequency view.
//
// One controller tick k, at t_k = k / fs, in this order:
//   1. sample the sensors: y = C_m x(t_k) (+ seeded Gaussian noise) (-> ADC quantization)
//   2. controller (TVC):   u = K_r [a_r v_r d_r](t_k) - K_f [x_m v_m a_m]
//   3. compensator:        u += its correction, from the LoopSignals of this tick
//   4. drive:              saturate |u| <= drive_limit (option), delay by delay_samples
//   5. log:                t_k, references, true and measured motion, the applied drive
//   6. integrate the plant over [t_k, t_k+1) with the drive held (zero-order hold):
//        linear model: x <- Phi x + Gamma u   (exact, matrix exponential)
//        valve-flow nonlinearity: classic Runge-Kutta 4, rk4_substeps per tick
//   7. check: a non-finite state or a table beyond 100 m means "diverged"; with the
//      stroke limit on, a table beyond its stroke (the actuator's end of travel, on the
//      true displacement) trips the interlock. Either stops the run and keeps the samples
//      up to then.
// With SimulationOptions::safety (safety.hpp): the sensor faults act on the measurements
// at the end of step 1 (the controller, the compensator and the log see them); the
// interlocks check the measurements and the drive after step 3 and, on a stop, scale the
// drive down before step 4. RunReport::events records every fault onset, trip and
// compensator fallback.
//
// Nonlinear valve flow (option): the linear flow k_q x_v becomes
//   k_q x_v sqrt(max(0, 1 - sgn(x_v) p_L / P_s)),
// the standard square-root law with supply pressure P_s, normalized so that its
// linearization at p_L = 0 is the linear model (the null leakage K_c p_L is kept as is).

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "shakearray/core/compensator.hpp"
#include "shakearray/core/loop_signals.hpp"
#include "shakearray/core/model.hpp"
#include "shakearray/core/motion.hpp"
#include "shakearray/core/simulation_options.hpp"
#include "shakearray/core/time_history.hpp"
#include "shakearray/core/dense_kernel.hpp"
#include "shakearray/core/sparse_rows.hpp"
#include "shakearray/core/zoh_step.hpp"

namespace shakearray {

enum class RunStatus { kOk, kSaturated, kInterlock, kDiverged };
[[nodiscard]] const char* to_string(RunStatus s) noexcept;

struct RunReport {
  RunStatus status = RunStatus::kOk;
  std::size_t samples = 0;     // ticks logged
  double stopped_at_s = -1.0;  // < 0: ran to the end
  std::size_t saturated_samples = 0;
  std::string message;  // for kInterlock and kDiverged: what and when
  std::vector<SafetyEvent> events;  // fault onsets, interlock trips, fallbacks, in time order
};

class Simulator {
 public:
  /// Validates, builds and discretizes the plant; throws std::invalid_argument. The
  /// compensator, if any, is stepped at every tick (order above).
  Simulator(const ModelParams& params, const SimulationOptions& options,
            std::unique_ptr<Compensator> compensator = nullptr);

  /// Runs one reference per table (or one shared by all). `log` is sized here, before the
  /// loop; the loop itself allocates nothing; nullptr keeps no log (the report alone). Never throws for what happens mid-run: the
  /// report says it. Throws std::invalid_argument for references of the wrong rate or count.
  RunReport run(std::span<const Reference> refs, TimeHistory* log);
  /// The same run, its rows handed to `sink` in blocks of kBlockRows as they are produced
  /// (the loop allocates nothing; the sink may).
  RunReport run(std::span<const Reference> refs, RunSink& sink);
  /// The same, the references read from sources block by block as the run goes (one per
  /// table, or one for all; they are rewound first): with a ReferenceStream and a sink that
  /// keeps nothing, a run of any length in memory that does not grow with it.
  RunReport run(std::span<ReferenceSource* const> sources, RunSink& sink);
  static constexpr std::size_t kBlockRows = 512;

  /// Frequency view of this digital loop, hold and delay included exactly: the N x N
  /// steady-state response of the sampled table accelerations to sampled sine references
  /// (references a = e^{jwt}, v = a/(jw), d = a/(jw)^2 per table) at f [Hz],
  ///   H_d = C_a [zI - Phi + z^{-d} Gamma K_fb C_m]^{-1} z^{-d} Gamma K_ref R(w),  z = e^{jwT}.
  /// Linear model only (no noise, quantization, saturation or valve nonlinearity). An LTI
  /// compensator enters through its discretization; an adaptive one is left out (then use
  /// an H1 estimate from a run).
  [[nodiscard]] Eigen::MatrixXcd digital_frf(double f_hz) const;

  /// Poles of this digital loop (z-plane), the same linear model as digital_frf: the
  /// state [x; compensator state; the drives of the last `delay_samples` ticks], its
  /// one-tick transition matrix's eigenvalues (LAPACK dgeev). An adaptive compensator is
  /// left out (TVC alone is checked). Stable when every |z| < 1.
  [[nodiscard]] Eigen::VectorXcd digital_loop_poles() const;
  /// The same digital loop as a discrete state space, one tick a step, for a compensator
  /// that needs the loop's path from its own output (filtered-x adaptation): the state of
  /// digital_loop_poles; inputs "table{i}.drive_correction", a correction added to each
  /// table's drive at a tick (before the delay); outputs "table{i}.measured_acceleration",
  /// each table's sensor signal at the tick (D = 0: a correction reaches the sensors a tick
  /// later at the earliest). Noise-free, linear, the compensator in this simulator included
  /// when LTI.
  [[nodiscard]] StateSpace digital_loop() const;
  /// Throws UnstableLoopError (loop.hpp) naming the poles with |z| >= 1 - 1e-9, each as
  /// |z| and the frequency arg(z) fs / (2 pi); a non-finite pole counts as unstable.
  void require_digital_stable() const;

  /// From the first tick at or after `t_s` on, the plant is `after`: a change during the
  /// test, such as the oil's bulk modulus falling (air, temperature) or the specimen's
  /// stiffness (damage). `after` has the same tables, specimen DOFs and TVC; the state
  /// carries over (its entries are physical quantities). The frequency views
  /// (digital_frf, digital_loop_poles) stay those of the plant before the change. Throws
  /// std::invalid_argument for an `after` of another shape or a negative time.
  void change_plant_at(double t_s, const ModelParams& after);

  [[nodiscard]] int n_tables() const noexcept { return n_tables_; }
  /// The compensator (nullptr if none), e.g. for its online estimates after a run.
  [[nodiscard]] const Compensator* compensator() const noexcept { return compensator_.get(); }
  [[nodiscard]] const SimulationOptions& options() const noexcept { return opt_; }

 private:
  struct TickResult {
    bool saturated = false;
  };
  // An event as the loop records it (no allocation), described after the run.
  struct RawEvent {
    int interlock = 0;  // index in opt_.safety.interlocks
    int table = 0;      // 0-based
    long long tick = 0;
    double value = 0.0;
  };
  void check_interlocks(long long k) noexcept;
  [[nodiscard]] double stop_gain(long long k) const noexcept;
  [[nodiscard]] std::vector<SafetyEvent> describe_events(std::size_t ticks) const;
  void reset() noexcept;
  // Tick k; its references are slot `slot` of the block buffers (of source 0 for every
  // table when `shared`).
  TickResult tick(std::size_t k, std::size_t slot, bool shared, double* row) noexcept;
  using Sparse = Eigen::SparseMatrix<double, Eigen::RowMajor>;
  // What a tick takes from the plant's parameters: one set before a change, one after.
  struct PlantTerms {
    ZohStep step;                     // x <- Phi x + Gamma u (zoh_step.hpp)
    Sparse A, B;                      // for the nonlinear derivatives
    Sparse C_meas, C_log;             // C_meas_, C_log_ below, sparse
    std::vector<double> flow_coeff;   // c_h k_q per table (nonlinear flow)
    std::vector<double> area;         // A_p per table
    // A linear table model (lti_table.hpp) only:
    Eigen::MatrixXd gamma_head;       // n x N: the part of Gamma the previous drive acts over (fractional delay)
    Eigen::MatrixXd D_meas, D_log;    // 5N x N, 3N x N: feedthrough of the drive held at t_k^- (u_old)
    Sparse C_motion;                  // 2N x n: each table's displacement and velocity
    // [C_meas; C_log; C_points] in one SIMD product (dense_kernel.hpp), where that is no
    // slower than the sparse products (small arrays, a black box's dense rows); else empty.
    DenseKernel outputs;
    // The specimen's named points (Specimen::output_names): their absolute accelerations.
    Eigen::MatrixXd C_points, D_points;
  };
  [[nodiscard]] PlantTerms plant_terms(const ModelParams& p, Eigen::MatrixXd* C_meas, Eigen::MatrixXd* C_log,
                                       Eigen::MatrixXd* A, Eigen::MatrixXd* B) const;
  void derivatives(const PlantTerms& p, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                   Eigen::VectorXd* xdot) const noexcept;
  [[nodiscard]] double quantize(double v, double range) const noexcept;
  [[nodiscard]] const PlantTerms& pt_now() const noexcept { return changed_ ? *after_ : before_; }
  // The ring's column holding the drive of `ago` ticks before this one (ago < its width).
  [[nodiscard]] Eigen::Index ring_slot(int ago) const noexcept {
    const auto h = static_cast<Eigen::Index>(ring_head_);
    return h >= ago ? h - ago : h + ring_.cols() - ago;
  }
  [[nodiscard]] Eigen::MatrixXcd lti_digital_frf(double f_hz) const;
  [[nodiscard]] StateSpace lti_digital_loop() const;

  ModelParams params_;
  SimulationOptions opt_;
  int n_tables_ = 0;
  double T_ = 0.0;
  Eigen::MatrixXd A_, B_;
  PlantTerms before_;                      // the plant (of the frequency views)
  std::unique_ptr<PlantTerms> after_;      // after change_plant_at's time, if set
  double change_at_s_ = 0.0;
  bool changed_ = false;                   // this run has passed change_at_s_
  Eigen::VectorXd balance_;         // balancing_scale(A_), for digital_frf
  Eigen::MatrixXd C_meas_;          // 5N x nx: m of loop_signals.hpp (x_m, v_m, a_m, p_m, F_m per table)
  Eigen::MatrixXd C_log_;           // 3N x nx: a, A_p p_L, p_L per table
  Eigen::MatrixXd K_ref_, K_fb_;    // N x 3N, N x 5N: the TVC law on r and m
  Eigen::MatrixXd S_ref_, S_meas_;  // loop signals from r and m (loop_signals.hpp)
  // The same, sparse, for the tick: each row reads a few states of one table.
  SparseRows K_ref_sparse_, K_fb_sparse_, S_ref_sparse_, S_meas_sparse_;  // the same, for the tick (sparse_rows.hpp)
  // Run state, sized in the constructor.
  Eigen::VectorXd x_, y_, r_, u_, u_applied_, k1_, k2_, k3_, k4_, xt_, logv_;
  Eigen::MatrixXd delay_line_;                 // N x (delay + 1), ring buffer
  // A linear table model: every drive delayed by its table's whole ticks (delay_samples plus
  // the command delay's), and the drive of the tick before (u_old) kept for the fractional
  // part and the feedthrough; ring of N x (max delay + 2).
  bool lti_ = false;
  bool fractional_ = false, feedthrough_ = false;
  std::vector<int> input_delay_;               // per table, whole ticks
  Eigen::MatrixXd ring_;
  std::size_t ring_head_ = 0;
  Eigen::VectorXd u_old_, du_, motion_, points_;
  Eigen::VectorXd outputs_;  // PlantTerms::outputs' result: measurements, log rows, points
  DenseKernel signals_kernel_;  // [S_ref S_meas] where a dense product pays (else empty)
  std::vector<double> block_;                  // kBlockRows rows for the sink
  std::vector<double> ref_a_, ref_v_, ref_d_;  // per source, kBlockRows references
  std::vector<std::string> channels_;
  std::unique_ptr<Compensator> compensator_;
  Eigen::VectorXd signals_;
  std::vector<double> correction_;
  std::vector<double> command_correction_;  // the command port's, 3 per table
  Eigen::VectorXd command_shift_;           // the same as a vector in r's layout
  bool shapes_command_ = false;
  std::size_t delay_head_ = 0;
  FaultInjector faults_;
  bool need_pressure_ = false;       // the delta-P and force sensors are read (compensator, interlock, fault)
  std::vector<char> tripped_;        // per interlock x table
  std::vector<RawEvent> trips_;      // capacity reserved: one per interlock x table
  enum class Stop { kNone, kControlled, kImmediate } stop_ = Stop::kNone;
  long long stop_tick_ = 0, zero_tick_ = 0, end_tick_ = 0, ramp_ticks_ = 1, after_ticks_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace shakearray
