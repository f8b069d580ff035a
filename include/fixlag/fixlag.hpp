// The umbrella header for programs that embed fixlag: everything of the
// library proper (target fixlag::fixlag) in one include,
//
//   #include <fixlag/fixlag.hpp>
//
// namely the public headers of common, core, kernels, factors, io, plugins
// and gnss. Not included, on purpose:
//  - fixlag/eval/...: the evaluation layer of the `fixlag` program (offline
//    runner, scoring against truth, fault sweep, reports); include it
//    yourself and link fixlag::eval if you need it;
//  - fixlag/plugins/kernel_plugin.hpp and kernel_abi.h: the authoring layer
//    of kernel plug-ins, which build against those two headers alone
//    (docs/plugins.md). Loading plug-ins is plugin_loader.hpp, included here.
// Including a module's headers one by one works as well; this header only
// saves finding them. The install test checks that it lists every public
// header of those modules.
#pragma once

// common: the error convention (Status, Result<T>), constants, geodesy,
// measurement records, the real-time memory set-up of a program.
#include "fixlag/common/constants.hpp"
#include "fixlag/common/geodesy.hpp"
#include "fixlag/common/realtime_memory.hpp"
#include "fixlag/common/records.hpp"
#include "fixlag/common/status.hpp"

// core: variables, factors, noise models, the fixed-lag smoothers.
#include "fixlag/core/batch_solver.hpp"
#include "fixlag/core/factor.hpp"
#include "fixlag/core/factor_graph.hpp"
#include "fixlag/core/key.hpp"
#include "fixlag/core/linear_factor.hpp"
#include "fixlag/core/manifold.hpp"
#include "fixlag/core/noise_model.hpp"
#include "fixlag/core/robust_kernel.hpp"
#include "fixlag/core/smoother.hpp"
#include "fixlag/core/values.hpp"

// kernels: robust kernels, the registry by name, switchable constraints.
#include "fixlag/kernels/conformance.hpp"
#include "fixlag/kernels/error_mixture.hpp"
#include "fixlag/kernels/floored_kernel.hpp"
#include "fixlag/kernels/kernel_descriptor.hpp"
#include "fixlag/kernels/kernel_params.hpp"
#include "fixlag/kernels/kernel_registry.hpp"
#include "fixlag/kernels/m_estimators.hpp"
#include "fixlag/kernels/mixture_kernel.hpp"
#include "fixlag/kernels/skewed_kernel.hpp"
#include "fixlag/kernels/switchable_factor.hpp"

// factors: GNSS and motion factors.
#include "fixlag/factors/attitude_factors.hpp"
#include "fixlag/factors/clock_factor.hpp"
#include "fixlag/factors/clock_noise.hpp"
#include "fixlag/factors/constant_velocity_factor.hpp"
#include "fixlag/factors/gnss_state.hpp"
#include "fixlag/factors/gravitation.hpp"
#include "fixlag/factors/imu_factor.hpp"
#include "fixlag/factors/imu_noise.hpp"
#include "fixlag/factors/imu_preintegration.hpp"
#include "fixlag/factors/imu_stream.hpp"
#include "fixlag/factors/isb_random_walk_factor.hpp"
#include "fixlag/factors/odometry_factor.hpp"
#include "fixlag/factors/prior_factor.hpp"
#include "fixlag/factors/pseudorange_factor.hpp"
#include "fixlag/factors/pseudorange_model.hpp"
#include "fixlag/factors/random_walk_factor.hpp"
#include "fixlag/factors/yaw_rate_factor.hpp"

// io: the measurement text format, ground truth, RINEX navigation, writers.
#include "fixlag/io/civil_time.hpp"
#include "fixlag/io/code_bias.hpp"
#include "fixlag/io/data_reader.hpp"
#include "fixlag/io/issue.hpp"
#include "fixlag/io/line_parser.hpp"
#include "fixlag/io/load.hpp"
#include "fixlag/io/rinex_nav.hpp"
#include "fixlag/io/rinex_obs.hpp"
#include "fixlag/io/sp3.hpp"
#include "fixlag/io/summary_writer.hpp"
#include "fixlag/io/trajectory_writer.hpp"
#include "fixlag/io/truth.hpp"

// plugins: loading kernels from shared libraries, the default registry.
#include "fixlag/plugins/plugin_loader.hpp"

// gnss: the GNSS problems, robustness policies, clock jumps, group delays,
// the single-epoch fix, the pseudorange front door.
#include "fixlag/gnss/atmosphere.hpp"
#include "fixlag/gnss/auto_adaptation.hpp"
#include "fixlag/gnss/backsubstitution.hpp"
#include "fixlag/gnss/broadcast_orbit.hpp"
#include "fixlag/gnss/carrier_smoothing.hpp"
#include "fixlag/gnss/clock_jump.hpp"
#include "fixlag/gnss/cn0_screen.hpp"
#include "fixlag/gnss/code_bias_estimation.hpp"
#include "fixlag/gnss/correlated_error_inflation.hpp"
#include "fixlag/gnss/early_outlier_monitor.hpp"
#include "fixlag/gnss/gnss_cv_problem.hpp"
#include "fixlag/gnss/gnss_imu_problem.hpp"
#include "fixlag/gnss/gnss_odo_problem.hpp"
#include "fixlag/gnss/gnss_time.hpp"
#include "fixlag/gnss/group_delay.hpp"
#include "fixlag/gnss/heading_alignment.hpp"
#include "fixlag/gnss/imu_options.hpp"
#include "fixlag/gnss/kernel_choice.hpp"
#include "fixlag/gnss/lock_in_guard.hpp"
#include "fixlag/gnss/problem.hpp"
#include "fixlag/gnss/relinearization.hpp"
#include "fixlag/gnss/rinex_epoch_source.hpp"
#include "fixlag/gnss/rinex_pseudoranges.hpp"
#include "fixlag/gnss/ring.hpp"
#include "fixlag/gnss/robust_pseudorange.hpp"
#include "fixlag/gnss/satellite_ephemerides.hpp"
#include "fixlag/gnss/signal_frequency.hpp"
#include "fixlag/gnss/signal_transmission.hpp"
#include "fixlag/gnss/single_epoch_fix.hpp"
#include "fixlag/gnss/skew_adaptation.hpp"
#include "fixlag/gnss/standstill_vote.hpp"
#include "fixlag/gnss/start_window.hpp"
#include "fixlag/gnss/zenith_wet_delay.hpp"
